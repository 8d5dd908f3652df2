#pragma once
/// depth_range: keeps the points whose depth from their sensor lies in [min, max].
#include "filters/cloud.hpp"

namespace fcgrasp {

struct DepthRangeParams {
    double min = 0.1;  ///< nearest kept depth, metres, >= 0
    double max = 2.0;  ///< farthest kept depth, metres, > min
    /// Throws InputError("depth_range", ...) unless 0 <= min < max and both are finite.
    void validate() const;
};

/// The depth of a point is z along the optical axis, (p - sensor_origin)·sensor_axis, when the
/// cloud has sensor axes (depth images). Without them (PCD scans give only a VIEWPOINT origin)
/// it falls back to the Euclidean range |p - sensor_origin|, which for a pinhole camera is >=
/// the z depth (equal on the optical axis), so a point at the image edge is cut slightly earlier
/// at `max`; the counter "along_optical_axis" (1 or 0) says which was used.
class DepthRange {
  public:
    using Params = DepthRangeParams;
    static constexpr const char* kName = "depth_range";
    /// Needs sensor origins (sensor axes are used when present); drops the organisation.
    static StageContract contract();
    explicit DepthRange(const Params& p);
    /// Keeps the points with min <= depth <= max (metres), in input order, with all their
    /// per-point fields. Non-finite points are dropped (counter "non_finite_dropped"); the
    /// output is unorganised. Counters "near_dropped", "far_dropped", "along_optical_axis".
    /// Throws InputError without sensor origins or if no point is in range.
    Cloud run(const Cloud& in, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
