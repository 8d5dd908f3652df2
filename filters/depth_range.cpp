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
    std::vector<std::uint32_t> keep;
    std::size_t non_finite = 0, near = 0, far = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (!in.positions[i].allFinite()) {
            ++non_finite;
            continue;
        }
        const double range = (in.positions[i] - in.sensor_origins[i]).norm();
        if (range < params_.min) {
            ++near;
        } else if (range > params_.max) {
            ++far;
        } else {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("non_finite_dropped", static_cast<double>(non_finite));
    report.add("near_dropped", static_cast<double>(near));
    report.add("far_dropped", static_cast<double>(far));
    require_points_left(kName, keep.size(), in.size(),
                        std::to_string(near) + " nearer than min = " + number_text(params_.min) +
                            ", " + std::to_string(far) + " farther than max = " +
                            number_text(params_.max) + " (metres from the sensor origin)");
    return in.subset(keep);
}

}  // namespace fcgrasp
