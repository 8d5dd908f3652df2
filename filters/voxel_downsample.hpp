#pragma once
/// voxel_downsample: one point per occupied voxel, at the centroid of its points.
#include "filters/stage.hpp"

namespace fcgrasp {

struct VoxelDownsampleParams {
    double leaf_size = 0.004;  ///< voxel edge, metres, > 0
    /// Throws InputError("voxel_downsample", "leaf_size = ... must be > 0") unless leaf_size is
    /// finite and > 0.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("leaf_size", leaf_size, "voxel edge, metres, > 0");
    }
};

class VoxelDownsample : public Stage<VoxelDownsample> {
  public:
    using Params = VoxelDownsampleParams;
    static constexpr const char* kName = "voxel_downsample";
    static constexpr const char* kDoc = "one point per occupied voxel (the centroid)";
    /// Needs nothing; makes new points; adds the dense points to the context.
    StageContract contract() const;
    explicit VoxelDownsample(const Params& p);
    /// Voxels are the cells [i, i+1)·leaf_size of the world grid through the origin; each
    /// occupied voxel gives its centroid, ordered by (z, y, x) voxel index like pcl::VoxelGrid.
    /// Normals are averaged and renormalised: unoriented normals are first flipped to agree with
    /// the voxel's first normal (so ±n do not cancel); inward normals are summed as they are, and
    /// a voxel whose sum vanishes is dropped (counter "opposing_normal_voxels_dropped"). A voxel's
    /// sensor is that of its first point; named fields are averaged. Hash grid, linear in the
    /// points plus a sort of the voxels. If the context has no dense points yet, the input's
    /// positions become them (the obstacles of the reachability test). Throws InputError if a
    /// coordinate / leaf_size exceeds 2^62.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
