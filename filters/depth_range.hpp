#pragma once
/// depth_range: keeps the points whose range from their sensor lies in [min, max].
#include "filters/cloud.hpp"

namespace fcgrasp {

struct DepthRangeParams {
    double min = 0.1;  ///< nearest kept range, metres, >= 0
    double max = 2.0;  ///< farthest kept range, metres, > min
    /// Throws InputError("depth_range", ...) unless 0 <= min < max and both are finite.
    void validate() const;
};

/// The Cloud does not store the sensor orientation, so the depth along the optical axis (camera
/// z) cannot be recovered; this stage uses the Euclidean range |p - sensor_origin| instead. For
/// a pinhole camera the range is >= the z depth (equal on the optical axis), so a point at the
/// image edge is cut slightly earlier at `max` than a z-depth cut would.
class DepthRange {
  public:
    using Params = DepthRangeParams;
    static constexpr const char* kName = "depth_range";
    /// Needs sensor origins; drops the organisation.
    static StageContract contract();
    explicit DepthRange(const Params& p);
    /// Keeps the points with min <= |p - sensor_origin| <= max (metres), in input order, with
    /// their normals and sensor origins. Non-finite points are dropped (counter
    /// "non_finite_dropped"); the output is unorganised. Counters "near_dropped",
    /// "far_dropped". Throws InputError without sensor origins or if no point is in range.
    Cloud run(const Cloud& in, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
