#include "filters/cloud.hpp"

namespace fcgrasp {
namespace {

std::vector<Eigen::Vector3d> gather(const std::vector<Eigen::Vector3d>& field,
                                    const std::vector<std::uint32_t>& keep) {
    std::vector<Eigen::Vector3d> out;
    if (field.empty()) return out;
    out.resize(keep.size());
    for (std::size_t j = 0; j < keep.size(); ++j) out[j] = field[keep[j]];
    return out;
}

}  // namespace

Cloud Cloud::subset(const std::vector<std::uint32_t>& keep) const {
    Cloud out;
    out.positions = gather(positions, keep);
    out.normals = gather(normals, keep);
    out.sensor_origins = gather(sensor_origins, keep);
    out.sensor_axes = gather(sensor_axes, keep);
    out.normals_inward = normals_inward;
    out.width = static_cast<std::uint32_t>(keep.size());
    out.height = 1;
    out.support_plane = support_plane;
    out.dense_positions = dense_positions;
    return out;
}

}  // namespace fcgrasp
