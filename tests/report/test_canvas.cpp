// The canvas: z-buffered discs, what is hidden behind them, fading and the final size.
#include <gtest/gtest.h>

#include <cmath>

#include "report/canvas.hpp"

namespace fcgrasp {
namespace {

/// A square patch of points in z = 0, facing the camera (inward normals -z), from -0.2 to 0.2 m,
/// seen straight on at 100 render px per metre, centred in a 100 x 100 canvas (s = 1).
struct Patch {
    View view;
    Canvas canvas{cv::Size(100, 100), 1};
    Patch() {
        view.scale = 100.0;
        view.cx = view.cy = 50.0;
        std::vector<Eigen::Vector3d> points, normals;
        for (int i = -10; i <= 10; ++i)
            for (int j = -10; j <= 10; ++j) {
                points.emplace_back(0.02 * i, 0.02 * j, 0.0);
                normals.emplace_back(0.0, 0.0, -1.0);
            }
        draw_surface(canvas, view, points, normals, 0.015);
        canvas.depth_tolerance = 0.01;
    }
};

/// The pixels of `layer` composited at full opacity over black: its coverage.
cv::Mat coverage(const Layer& layer) {
    cv::Mat out(100, 100, CV_8UC3, cv::Scalar::all(0));
    layer.composite(out, 1.0);
    return out;
}

TEST(Canvas, DiscsFillThePatchWithItsDepth) {
    const Patch p;
    ASSERT_EQ(p.canvas.colour.size(), cv::Size(100, 100));
    // Inside the patch: the surface at depth 0 and shaded (not background); outside: nothing.
    EXPECT_NEAR(p.canvas.depth.at<double>(50, 50), 0.0, 1e-12);
    EXPECT_NE(p.canvas.colour.at<cv::Vec3b>(50, 50), cv::Vec3b(255, 255, 255));
    EXPECT_TRUE(std::isinf(p.canvas.depth.at<double>(2, 2)));
    EXPECT_EQ(p.canvas.colour.at<cv::Vec3b>(2, 2), cv::Vec3b(255, 255, 255));
}

TEST(Canvas, PointsBehindTheSurfaceAreHidden) {
    const Patch p;
    EXPECT_TRUE(p.canvas.visible(p.view.project({0.05, 0.05, 0.1})));     // in front
    EXPECT_TRUE(p.canvas.visible(p.view.project({0.05, 0.05, -0.005})));  // within tolerance
    EXPECT_FALSE(p.canvas.visible(p.view.project({0.05, 0.05, -0.1})));   // behind
    EXPECT_TRUE(p.canvas.visible(p.view.project({0.4, 0.0, -0.1})));      // beside
    EXPECT_TRUE(p.canvas.visible({-5.0, 500.0, 1.0}));                    // off the canvas
}

TEST(Canvas, SegmentsSplitIntoFrontAndBack) {
    const Patch p;
    Layer front(p.canvas.colour), back(p.canvas.colour);
    // From behind the patch's centre out past its edge at x = 0.2 + disc radius.
    draw_segment(p.canvas, p.view, {0.0, 0.0, -0.1}, {0.45, 0.0, -0.1}, cv::Scalar(255, 255, 255),
                 1, front, back);
    const cv::Mat f = coverage(front), b = coverage(back);
    // v = 50 is the segment's row; u = 60 is x = 0.1 m (behind), u = 90 is x = 0.4 m (clear).
    EXPECT_EQ(b.at<cv::Vec3b>(50, 60), cv::Vec3b(255, 255, 255));
    EXPECT_EQ(f.at<cv::Vec3b>(50, 60), cv::Vec3b(0, 0, 0));
    EXPECT_EQ(f.at<cv::Vec3b>(50, 90), cv::Vec3b(255, 255, 255));
    EXPECT_EQ(b.at<cv::Vec3b>(50, 90), cv::Vec3b(0, 0, 0));
}

TEST(Canvas, FadedCopyLeavesTheOriginalAlone) {
    Canvas canvas(cv::Size(10, 8), 3);
    ASSERT_EQ(canvas.colour.size(), cv::Size(30, 24));
    canvas.colour.setTo(cv::Scalar(0, 0, 0));
    const Canvas faded = faded_copy(canvas, 0.25);
    // 0.25 of black and 0.75 of the white background.
    EXPECT_EQ(faded.colour.at<cv::Vec3b>(5, 5), cv::Vec3b(191, 191, 191));
    EXPECT_EQ(canvas.colour.at<cv::Vec3b>(5, 5), cv::Vec3b(0, 0, 0));
    // finish() scales back to the final size.
    EXPECT_EQ(finish(faded).size(), cv::Size(10, 8));
    EXPECT_EQ(finish(faded).at<cv::Vec3b>(4, 4), cv::Vec3b(191, 191, 191));
}

}  // namespace
}  // namespace fcgrasp
