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

StageContract DepthRange::contract() const {
    StageContract c;
    c.needs = kFieldSensors;
    c.selects = true;
    return c;
}

DepthRange::DepthRange(const Params& p) : params_(p) { params_.validate(); }

StageOutput DepthRange::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    if (!in.has_sensors()) {
        throw InputError(kName,
                         "input has no sensors; the range is measured from each point's sensor "
                         "(give the source a pose or VIEWPOINT, or use crop_box)");
    }
    const bool along_axis = in.has_sensor_axes();
    const std::size_t n = in.size();
    // Per sensor, depth = a·p + b: a = axis, b = -axis·origin (or the range from the origin).
    struct Gauge {
        Eigen::Vector3f origin, axis;
    };
    std::vector<Gauge> gauges;
    for (const Sensor& s : in.sensors)
        gauges.push_back({s.origin().cast<float>(), s.axis().cast<float>()});
    const float lo = static_cast<float>(params_.min), hi = static_cast<float>(params_.max);
    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    std::size_t near = 0, far = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const Gauge& g = gauges[in.sensor_ids.empty() ? 0 : in.sensor_ids[i]];
        const Eigen::Vector3f d = in.positions[i] - g.origin;
        const float depth = along_axis ? d.dot(g.axis) : d.norm();
        if (depth < lo) {
            ++near;
        } else if (depth > hi) {
            ++far;
        } else {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("near_dropped", static_cast<double>(near));
    report.add("far_dropped", static_cast<double>(far));
    report.add("along_optical_axis", along_axis ? 1.0 : 0.0);
    require_points_left(
        kName, keep.size(), in.size(),
        std::to_string(near) + " nearer than min = " + number_text(params_.min) + ", " +
            std::to_string(far) + " farther than max = " + number_text(params_.max) +
            (along_axis ? " (metres along the optical axis)" : " (metres from the sensor origin)"));
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
