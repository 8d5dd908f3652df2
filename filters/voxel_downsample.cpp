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
    const std::vector<std::uint32_t> finite = finite_indices(in);
    report.add("non_finite_dropped", static_cast<double>(in.size() - finite.size()));
    const bool normals = in.has_normals(), origins = in.has_sensor_origins(),
               axes = in.has_sensor_axes();

    // Unlike pcl::VoxelGrid (which warns and returns the input when the grid overflows int32),
    // 64-bit keys make any grid fit; only keys beyond 2^62 are refused.
    CellIndex voxels(finite.size() / 4);
    std::vector<std::uint32_t> voxel_of(finite.size());
    for (std::size_t j = 0; j < finite.size(); ++j) {
        CellKey key;
        if (!cell_of(in.positions[finite[j]], params_.leaf_size, key)) {
            throw InputError(kName, "leaf_size = " + number_text(params_.leaf_size) +
                                        " is too small for point " +
                                        vector_text(in.positions[finite[j]]) +
                                        "; the voxel index exceeds 2^62");
        }
        voxel_of[j] = voxels.insert(key);
    }
    // Output slots in (z, y, x) voxel order, as pcl::VoxelGrid.
    const std::vector<CellKey>& keys = voxels.keys();
    const std::size_t num_voxels = keys.size();
    std::vector<std::uint32_t> order(num_voxels);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
        const CellKey& ka = keys[a];
        const CellKey& kb = keys[b];
        return std::tie(ka[2], ka[1], ka[0]) < std::tie(kb[2], kb[1], kb[0]);
    });
    std::vector<std::uint32_t> slot(num_voxels);
    for (std::uint32_t r = 0; r < num_voxels; ++r) slot[order[r]] = r;

    // Sums straight into the output fields (exact sizes, so memory is touched once), in input
    // order per voxel; the first point of a voxel is its normal reference.
    Cloud out;
    out.normals_inward = in.normals_inward;
    out.support_plane = in.support_plane;
    out.positions.assign(num_voxels, Eigen::Vector3d::Zero());
    if (normals) out.normals.assign(num_voxels, Eigen::Vector3d::Zero());
    if (origins) out.sensor_origins.assign(num_voxels, Eigen::Vector3d::Zero());
    if (axes) out.sensor_axes.assign(num_voxels, Eigen::Vector3d::Zero());
    std::vector<std::uint32_t> first(num_voxels, 0), count(num_voxels, 0);
    for (std::size_t j = 0; j < finite.size(); ++j) {
        const std::uint32_t i = finite[j];
        const std::uint32_t v = slot[voxel_of[j]];
        if (count[v]++ == 0) first[v] = i;
        out.positions[v] += in.positions[i];
        if (normals) {
            const Eigen::Vector3d& m = in.normals[i];
            const bool flip = !in.normals_inward && m.dot(in.normals[first[v]]) < 0.0;
            out.normals[v] += flip ? Eigen::Vector3d(-m) : m;
        }
        if (origins) out.sensor_origins[v] += in.sensor_origins[i];
        if (axes) out.sensor_axes[v] += in.sensor_axes[i];
    }
    // Averages, compacting away the voxels whose normals cancel.
    std::size_t kept = 0, opposing = 0;
    for (std::size_t v = 0; v < num_voxels; ++v) {
        const double n = static_cast<double>(count[v]);
        if (normals) {
            const double length = out.normals[v].norm();
            if (!(length > 1e-9 * n)) {
                ++opposing;
                continue;
            }
            out.normals[kept] = out.normals[v] / length;
        }
        out.positions[kept] = out.positions[v] / n;
        if (origins) out.sensor_origins[kept] = out.sensor_origins[v] / n;
        if (axes) {
            const double length = out.sensor_axes[v].norm();
            out.sensor_axes[kept] = length > 1e-9 * n ? Eigen::Vector3d(out.sensor_axes[v] / length)
                                                      : in.sensor_axes[first[v]];
        }
        ++kept;
    }
    out.positions.resize(kept);
    if (normals) out.normals.resize(kept);
    if (origins) out.sensor_origins.resize(kept);
    if (axes) out.sensor_axes.resize(kept);
    if (!in.dense_positions.empty()) {
        out.dense_positions = in.dense_positions;
    } else {
        out.dense_positions.resize(finite.size());
        for (std::size_t j = 0; j < finite.size(); ++j) {
            out.dense_positions[j] = in.positions[finite[j]];
        }
    }
    if (normals) report.add("opposing_normal_voxels_dropped", static_cast<double>(opposing));
    require_points_left(kName, out.size(), in.size(),
                        "every voxel had opposing inward normals; lower leaf_size");
    out.width = static_cast<std::uint32_t>(out.size());
    out.height = 1;
    return out;
}

}  // namespace fcgrasp
