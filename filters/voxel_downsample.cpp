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

StageContract VoxelDownsample::contract() const {
    StageContract c;
    c.adds = kContextDensePoints;
    return c;
}

VoxelDownsample::VoxelDownsample(const Params& p) : params_(p) { params_.validate(); }

StageOutput VoxelDownsample::compute(const Cloud& in, PipelineContext& context,
                                     StageReport& report) const {
    const std::size_t n = in.size();
    const bool normals = in.has_normals(), ids = !in.sensor_ids.empty();

    // Unlike pcl::VoxelGrid (which warns and returns the input when the grid overflows int32),
    // 64-bit keys make any grid fit; only keys beyond 2^62 are refused.
    std::vector<std::uint32_t> voxel_of(n);
    std::vector<std::uint32_t> order;
    std::size_t num_voxels = 0;
    if (const std::optional<PackedGrid> grid = PackedGrid::make(in.positions, params_.leaf_size)) {
        // The common case: one 64-bit key per voxel, whose order is the (z, y, x) order.
        PackedIndex voxels(n / 4);
        for (std::size_t i = 0; i < n; ++i) voxel_of[i] = voxels.insert(grid->key(in.positions[i]));
        const std::vector<std::uint64_t>& keys = voxels.keys();
        num_voxels = keys.size();
        order.resize(num_voxels);
        std::iota(order.begin(), order.end(), 0u);
        std::sort(order.begin(), order.end(),
                  [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
    } else {
        CellIndex voxels(n / 4);
        for (std::size_t i = 0; i < n; ++i) {
            CellKey key;
            if (!cell_of(in.positions[i], params_.leaf_size, key)) {
                throw InputError(kName, "leaf_size = " + number_text(params_.leaf_size) +
                                            " is too small for point " +
                                            vector_text(in.positions[i]) +
                                            "; the voxel index exceeds 2^62");
            }
            voxel_of[i] = voxels.insert(key);
        }
        const std::vector<CellKey>& keys = voxels.keys();
        num_voxels = keys.size();
        order.resize(num_voxels);
        std::iota(order.begin(), order.end(), 0u);
        std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
            const CellKey& ka = keys[a];
            const CellKey& kb = keys[b];
            return std::tie(ka[2], ka[1], ka[0]) < std::tie(kb[2], kb[1], kb[0]);
        });
    }
    // Output slots in (z, y, x) voxel order, as pcl::VoxelGrid.
    std::vector<std::uint32_t> slot(num_voxels);
    for (std::uint32_t r = 0; r < num_voxels; ++r) slot[order[r]] = r;

    // Sums in double, in input order per voxel; the first point of a voxel is its normal
    // reference and gives its sensor.
    std::vector<Eigen::Vector3d> position_sum(num_voxels, Eigen::Vector3d::Zero());
    std::vector<Eigen::Vector3d> normal_sum;
    if (normals) normal_sum.assign(num_voxels, Eigen::Vector3d::Zero());
    std::vector<std::vector<double>> field_sum(in.fields.size(),
                                               std::vector<double>(num_voxels, 0.0));
    std::vector<std::uint32_t> first(num_voxels, 0), count(num_voxels, 0);
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t v = slot[voxel_of[i]];
        if (count[v]++ == 0) first[v] = static_cast<std::uint32_t>(i);
        position_sum[v] += in.positions[i].cast<double>();
        if (normals) {
            const Eigen::Vector3d m = in.normals[i].cast<double>();
            const bool flip = !in.normals_inward && in.normals[i].dot(in.normals[first[v]]) < 0.0f;
            normal_sum[v] += flip ? Eigen::Vector3d(-m) : m;
        }
        for (std::size_t f = 0; f < in.fields.size(); ++f)
            field_sum[f][v] += in.fields[f].values[i];
    }
    // Averages, skipping the voxels whose normals cancel.
    Cloud out;
    out.normals_inward = in.normals_inward;
    out.sensors = in.sensors;
    out.positions.reserve(num_voxels);
    if (normals) out.normals.reserve(num_voxels);
    if (ids) out.sensor_ids.reserve(num_voxels);
    for (const PointField& f : in.fields) out.fields.push_back({f.name, {}});
    std::size_t opposing = 0;
    for (std::size_t v = 0; v < num_voxels; ++v) {
        const double c = static_cast<double>(count[v]);
        if (normals) {
            const double length = normal_sum[v].norm();
            if (!(length > 1e-9 * c)) {
                ++opposing;
                continue;
            }
            out.normals.push_back((normal_sum[v] / length).cast<float>());
        }
        out.positions.push_back((position_sum[v] / c).cast<float>());
        if (ids) out.sensor_ids.push_back(in.sensor_ids[first[v]]);
        for (std::size_t f = 0; f < in.fields.size(); ++f)
            out.fields[f].values.push_back(static_cast<float>(field_sum[f][v] / c));
    }
    if (context.dense_positions.empty()) context.dense_positions = in.positions;
    if (normals) report.add("opposing_normal_voxels_dropped", static_cast<double>(opposing));
    require_points_left(kName, out.size(), in.size(),
                        "every voxel had opposing inward normals; lower leaf_size");
    return StageOutput::new_cloud(std::move(out));
}

}  // namespace fcgrasp
