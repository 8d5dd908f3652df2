#pragma once
/// The colours of the report picture and the grasps PLY.
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

namespace fcgrasp {

/// Background colour of the panels (BGR): white.
inline cv::Scalar report_background() { return {255, 255, 255}; }

/// The colour of finger `finger` (0..3) as RGB, used in the picture and in the grasps PLY:
/// red, blue, green, orange. Throws InputError("report", ...) for another finger.
std::array<std::uint8_t, 3> finger_colour_rgb(int finger);

/// finger_colour_rgb() as an OpenCV BGR colour.
cv::Scalar finger_bgr(int finger);

/// The tint of inferred surface (points with observed = 0, completed by complete_symmetry), BGR:
/// lavender, unlike the finger colours and the viridis map.
cv::Scalar inferred_bgr();

/// OpenCV's viridis map (cv::COLORMAP_VIRIDIS) at `t` in [0, 1] (clamped; NaN gives 0), BGR:
/// 0 is its dark violet end, 1 its yellow end; `t` is quantised to the map's 256 entries.
cv::Scalar viridis_bgr(double t);

}  // namespace fcgrasp
