#include "filters/cloud.hpp"

namespace fcgrasp {

Cloud Cloud::subset(const std::vector<std::uint32_t>& keep) const {
    Cloud out;
    out.positions.reserve(keep.size());
    for (const std::uint32_t i : keep) out.positions.push_back(positions[i]);
    if (has_normals()) {
        out.normals.reserve(keep.size());
        for (const std::uint32_t i : keep) out.normals.push_back(normals[i]);
    }
    if (has_sensor_origins()) {
        out.sensor_origins.reserve(keep.size());
        for (const std::uint32_t i : keep) out.sensor_origins.push_back(sensor_origins[i]);
    }
    out.normals_inward = normals_inward;
    out.width = static_cast<std::uint32_t>(keep.size());
    out.height = 1;
    out.support_plane = support_plane;
    out.dense_positions = dense_positions;
    return out;
}

}  // namespace fcgrasp
