// The colours of the picture: OpenCV's viridis for epsilon, fixed finger colours.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "grasp/error.hpp"
#include "report/colours.hpp"

namespace fcgrasp {
namespace {

/// OpenCV's viridis of the 8-bit `value`, BGR.
cv::Scalar opencv_viridis(int value) {
    cv::Mat one(1, 1, CV_8UC1, cv::Scalar(value)), bgr;
    cv::applyColorMap(one, bgr, cv::COLORMAP_VIRIDIS);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    return {c[0] * 1.0, c[1] * 1.0, c[2] * 1.0};
}

TEST(Colours, ViridisEndpointsAreOpenCvsAndTheKnownViridis) {
    EXPECT_EQ(viridis_bgr(0.0), opencv_viridis(0));
    EXPECT_EQ(viridis_bgr(1.0), opencv_viridis(255));
    EXPECT_EQ(viridis_bgr(0.5), opencv_viridis(128));
    // matplotlib's viridis: #440154 (dark violet) to #fde725 (yellow), BGR here.
    const cv::Scalar lo = viridis_bgr(0.0), hi = viridis_bgr(1.0);
    const double lo_bgr[3] = {84, 1, 68}, hi_bgr[3] = {37, 231, 253};
    for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(lo[k], lo_bgr[k], 1.0) << k;
        EXPECT_NEAR(hi[k], hi_bgr[k], 1.0) << k;
    }
}

TEST(Colours, ViridisClampsOutOfRangeValues) {
    EXPECT_EQ(viridis_bgr(-3.0), viridis_bgr(0.0));
    EXPECT_EQ(viridis_bgr(7.0), viridis_bgr(1.0));
    EXPECT_EQ(viridis_bgr(std::numeric_limits<double>::quiet_NaN()), viridis_bgr(0.0));
    // Brighter towards 1 (green channel rises monotonically along viridis).
    EXPECT_LT(viridis_bgr(0.25)[1], viridis_bgr(0.75)[1]);
}

TEST(Colours, FingersAreRedBlueGreenOrange) {
    EXPECT_EQ(finger_colour_rgb(0), (std::array<std::uint8_t, 3>{220, 30, 40}));
    EXPECT_EQ(finger_colour_rgb(1), (std::array<std::uint8_t, 3>{30, 90, 220}));
    EXPECT_EQ(finger_colour_rgb(2), (std::array<std::uint8_t, 3>{20, 160, 60}));
    EXPECT_EQ(finger_colour_rgb(3), (std::array<std::uint8_t, 3>{245, 140, 0}));
    EXPECT_EQ(finger_bgr(0), cv::Scalar(40, 30, 220));
    try {
        finger_colour_rgb(4);
        ADD_FAILURE() << "no error for finger 4";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "report");
        EXPECT_EQ(e.message(), "finger = 4 must be in [0, 3]");
    }
}

}  // namespace
}  // namespace fcgrasp
