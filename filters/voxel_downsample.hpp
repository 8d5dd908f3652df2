#pragma once
/// voxel_downsample: one point per occupied voxel, at the centroid of its points.
#include "filters/cloud.hpp"

namespace fcgrasp {

struct VoxelDownsampleParams {
    double leaf_size = 0.004;  ///< voxel edge, metres, > 0
    /// Throws InputError("voxel_downsample", "leaf_size = ... must be > 0") unless leaf_size is
    /// finite and > 0.
    void validate() const;
};

class VoxelDownsample {
  public:
    using Params = VoxelDownsampleParams;
    static constexpr const char* kName = "voxel_downsample";
    /// Needs nothing; drops the organisation.
    static StageContract contract();
    explicit VoxelDownsample(const Params& p);
    /// Voxels are the cells [i, i+1)·leaf_size of the world grid through the origin; each
    /// occupied voxel gives its centroid, ordered by (z, y, x) voxel index like pcl::VoxelGrid.
    /// Normals are averaged and renormalised: unoriented normals are first flipped to agree with
    /// the voxel's first normal (so ±n do not cancel); inward normals are summed as they are, and
    /// a voxel whose sum vanishes is dropped (counter "opposing_normal_voxels_dropped"). Sensor
    /// origins are averaged; sensor axes are averaged and renormalised (the voxel's first axis
    /// if they cancel). Hash grid, linear in the points plus a sort of the voxels. If the input has
    /// no dense_positions, the output's are the input's finite positions (kept for ray casting),
    /// else they carry over. Non-finite points are dropped (counter "non_finite_dropped"); the
    /// output is unorganised. Throws InputError if a coordinate / leaf_size exceeds 2^62.
    Cloud run(const Cloud& in, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
