#pragma once
/// depth_range: keeps the points whose depth from their sensor lies in [min, max].
#include "filters/stage.hpp"

namespace fcgrasp {

struct DepthRangeParams {
    double min = 0.1;  ///< nearest kept depth, metres, >= 0
    double max = 2.0;  ///< farthest kept depth, metres, > min
    /// Throws InputError("depth_range", ...) unless 0 <= min < max and both are finite.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("min", min, "nearest kept depth, metres, >= 0");
        v("max", max, "farthest kept depth, metres, > min");
    }
};

/// The depth of a point is z along its sensor's optical axis, (p - origin)·axis, when every
/// sensor is a camera with a known axis (depth images). Otherwise (PCD scans give only a
/// VIEWPOINT origin) it falls back to the Euclidean range |p - origin|, which for a pinhole camera
/// is >= the z depth (equal on the optical axis), so a point at the image edge is cut slightly
/// earlier at `max`; the counter "along_optical_axis" (1 or 0) says which was used.
class DepthRange : public Stage<DepthRange> {
  public:
    using Params = DepthRangeParams;
    static constexpr const char* kName = "depth_range";
    static constexpr const char* kDoc =
        "keep the points whose depth along their camera's optical axis (z) lies in [min, max]; the "
        "straight-line range from the sensor when only its position is known (PCD VIEWPOINT)";
    /// Needs sensors; selects.
    StageContract contract() const;
    explicit DepthRange(const Params& p);
    const Params& params() const { return params_; }
    /// Keeps the points with min <= depth <= max (metres), in input order. Counters
    /// "near_dropped", "far_dropped", "along_optical_axis". Throws InputError without sensors or
    /// if no point is in range.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
