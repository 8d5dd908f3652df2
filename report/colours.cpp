#include "report/colours.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "grasp/error.hpp"

namespace fcgrasp {

std::array<std::uint8_t, 3> finger_colour_rgb(int finger) {
    static const std::array<std::uint8_t, 3> colours[4] = {
        {{220, 30, 40}}, {{30, 90, 220}}, {{20, 160, 60}}, {{245, 140, 0}}};
    if (finger < 0 || finger > 3)
        throw InputError("report", "finger = " + std::to_string(finger) + " must be in [0, 3]");
    return colours[finger];
}

cv::Scalar finger_bgr(int finger) {
    const std::array<std::uint8_t, 3> rgb = finger_colour_rgb(finger);
    return {rgb[2] * 1.0, rgb[1] * 1.0, rgb[0] * 1.0};
}

cv::Scalar inferred_bgr() { return {200.0, 130.0, 170.0}; }  // lavender: no finger has it

cv::Scalar viridis_bgr(double t) {
    // The map once, as a 256-entry table: applyColorMap works on images, not single values.
    static const cv::Mat table = [] {
        cv::Mat ramp(1, 256, CV_8UC1), bgr;
        for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
        cv::applyColorMap(ramp, bgr, cv::COLORMAP_VIRIDIS);
        return bgr;
    }();
    const double clamped = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
    const cv::Vec3b c = table.at<cv::Vec3b>(0, static_cast<int>(std::lround(clamped * 255.0)));
    return {c[0] * 1.0, c[1] * 1.0, c[2] * 1.0};
}

}  // namespace fcgrasp
