#include "filters/voxel_downsample.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <tuple>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void VoxelDownsampleParams::validate() const {
    if (!std::isfinite(leaf_size) || !(leaf_size > 0.0)) {
        throw InputError(VoxelDownsample::kName,
                         "leaf_size = " + number_text(leaf_size) + " must be > 0");
    }
}

StageContract VoxelDownsample::contract() { return {0, 0, kFieldOrganised}; }

VoxelDownsample::VoxelDownsample(const Params& p) : params_(p) { params_.validate(); }

Cloud VoxelDownsample::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    const Cloud finite = finite_copy(in, report);
    const std::size_t n = finite.size();

    // Unlike pcl::VoxelGrid (which warns and returns the input when the grid overflows int32),
    // 64-bit keys make any grid fit; only keys beyond 2^62 are refused.
    constexpr double kMaxKey = 4.611686018427387904e18;
    using Key = std::array<std::int64_t, 3>;
    std::vector<Key> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a) {
            const double cell = std::floor(finite.positions[i][a] / params_.leaf_size);
            if (!(std::abs(cell) < kMaxKey)) {
                throw InputError(kName, "leaf_size = " + number_text(params_.leaf_size) +
                                            " is too small for point " +
                                            vector_text(finite.positions[i]) +
                                            "; the voxel index exceeds 2^62");
            }
            keys[i][a] = static_cast<std::int64_t>(cell);
        }
    }
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    // Stable, so the first point of a voxel is its first in input order (the normal reference).
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        const Key& ka = keys[a];
        const Key& kb = keys[b];
        return std::tie(ka[2], ka[1], ka[0]) < std::tie(kb[2], kb[1], kb[0]);
    });

    Cloud out;
    out.normals_inward = finite.normals_inward;
    out.support_plane = finite.support_plane;
    out.dense_positions = in.dense_positions.empty() ? finite.positions : in.dense_positions;
    std::size_t opposing = 0;
    for (std::size_t begin = 0; begin < n;) {
        std::size_t end = begin + 1;
        while (end < n && keys[order[end]] == keys[order[begin]]) ++end;
        const double count = static_cast<double>(end - begin);
        Eigen::Vector3d position = Eigen::Vector3d::Zero();
        Eigen::Vector3d normal = Eigen::Vector3d::Zero();
        Eigen::Vector3d origin = Eigen::Vector3d::Zero();
        const Eigen::Vector3d reference =
            finite.has_normals() ? finite.normals[order[begin]] : Eigen::Vector3d::Zero();
        for (std::size_t j = begin; j < end; ++j) {
            const std::uint32_t i = order[j];
            position += finite.positions[i];
            if (finite.has_normals()) {
                const Eigen::Vector3d& m = finite.normals[i];
                normal += (!finite.normals_inward && m.dot(reference) < 0.0) ? -m : m;
            }
            if (finite.has_sensor_origins()) origin += finite.sensor_origins[i];
        }
        begin = end;
        if (finite.has_normals()) {
            const double length = normal.norm();
            if (!(length > 1e-9 * count)) {
                ++opposing;
                continue;
            }
            out.normals.push_back(normal / length);
        }
        out.positions.push_back(position / count);
        if (finite.has_sensor_origins()) out.sensor_origins.push_back(origin / count);
    }
    if (finite.has_normals()) {
        report.add("opposing_normal_voxels_dropped", static_cast<double>(opposing));
    }
    require_points_left(kName, out.size(), in.size(),
                        "every voxel had opposing inward normals; lower leaf_size");
    out.width = static_cast<std::uint32_t>(out.size());
    out.height = 1;
    return out;
}

}  // namespace fcgrasp
