#pragma once
/// Text in the report picture: numbers, captions and wrapped lines in OpenCV's Hershey font.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace fcgrasp {

/// The font of every text in the picture.
constexpr int kReportFont = cv::FONT_HERSHEY_SIMPLEX;

/// `value` with `decimals` digits after the point ("%.*f").
std::string format_fixed(double value, int decimals);

/// `text` with every non-ASCII byte replaced by '?': Hershey fonts draw ASCII only.
std::string ascii(const std::string& text);

/// The words of `text` (made ascii()) in lines no wider than `width_px` pixels at `font_scale`
/// and `thickness`; a single word wider than that gets a line of its own.
std::vector<std::string> wrap_lines(const std::string& text, double font_scale, int thickness,
                                    int width_px);

/// Draws a panel's title at its top left and up to two lines of explanation below it (empty
/// lines are skipped).
void draw_caption(cv::Mat& panel, const std::string& title, const std::string& line1,
                  const std::string& line2 = "");

}  // namespace fcgrasp
