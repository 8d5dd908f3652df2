#include "filters/depth_range.hpp"

#include <cmath>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void DepthRangeParams::validate() const {
    if (!std::isfinite(min) || min < 0.0) {
        throw InputError(DepthRange::kName, "min = " + number_text(min) + " must be >= 0");
    }
    if (!std::isfinite(max) || !(max > min)) {
        throw InputError(DepthRange::kName, "max = " + number_text(max) +
                                                " must be finite and > min = " + number_text(min));
    }
}

StageContract DepthRange::contract() { return {kFieldSensorOrigins, 0, kFieldOrganised}; }

DepthRange::DepthRange(const Params& p) : params_(p) { params_.validate(); }

Cloud DepthRange::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    if (!in.has_sensor_origins()) {
        throw InputError(kName,
                         "input has no sensor origins; the range is measured from each point's "
                         "sensor origin");
    }
    const bool along_axis = in.has_sensor_axes();
    const std::size_t n = in.size();
    // One pass that only classifies, so the output fields are allocated once at their final size.
    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    std::size_t non_finite = 0, near = 0, far = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = in.positions[i];
        if (!p.allFinite()) {
            ++non_finite;
            continue;
        }
        const Eigen::Vector3d d = p - in.sensor_origins[i];
        const double depth = along_axis ? d.dot(in.sensor_axes[i]) : d.norm();
        if (depth < params_.min) {
            ++near;
        } else if (depth > params_.max) {
            ++far;
        } else {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("non_finite_dropped", static_cast<double>(non_finite));
    report.add("near_dropped", static_cast<double>(near));
    report.add("far_dropped", static_cast<double>(far));
    report.add("along_optical_axis", along_axis ? 1.0 : 0.0);
    require_points_left(
        kName, keep.size(), in.size(),
        std::to_string(near) + " nearer than min = " + number_text(params_.min) + ", " +
            std::to_string(far) + " farther than max = " + number_text(params_.max) +
            (along_axis ? " (metres along the optical axis)" : " (metres from the sensor origin)"));
    return in.subset(keep);
}

}  // namespace fcgrasp
