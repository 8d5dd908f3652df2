#pragma once
/// Where things are in the report picture: 2 x 2 panels, or two panels above a banner.
#include <opencv2/core.hpp>

namespace fcgrasp {

/// The picture's size, pixels (columns x rows): 2 x 2 panels of kPanelWidth x kPanelHeight.
constexpr int kReportWidth = 1600;
constexpr int kReportHeight = 1200;
constexpr int kPanelWidth = 800;
constexpr int kPanelHeight = 600;

/// Panel `index` (0 = (a), 1 = (b), 2 = (c), 3 = (d)) of the picture.
inline cv::Rect report_panel(int index) {
    return {(index % 2) * kPanelWidth, (index / 2) * kPanelHeight, kPanelWidth, kPanelHeight};
}

/// The banner of an empty result: the whole bottom row.
inline cv::Rect report_banner() { return {0, kPanelHeight, kReportWidth, kPanelHeight}; }

/// Final pixels above a panel's drawing kept free for its caption (title and two lines).
constexpr double kCaptionHeight = 100.0;
/// Final pixels kept free at a panel's other edges.
constexpr double kPanelMargin = 30.0;

}  // namespace fcgrasp
