// The view of the report: rotation from the principal axes, projection, fit and point spacing.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "report/view.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Unit normal and in-plane axes of the tilted plane the fixture lies in.
const Eigen::Vector3d kNormal = Eigen::Vector3d(1, 1, 1).normalized();
const Eigen::Vector3d kLong = Eigen::Vector3d(1, -1, 0).normalized();
const Eigen::Vector3d kShort = kNormal.cross(kLong);

/// A 31 x 21 grid of spacing `step` m in that plane, longer along kLong, centred on (1, 2, 3).
std::vector<Eigen::Vector3d> flat_grid(double step) {
    std::vector<Eigen::Vector3d> points;
    for (int i = -15; i <= 15; ++i)
        for (int j = -10; j <= 10; ++j)
            points.push_back(Eigen::Vector3d(1, 2, 3) + step * (i * kLong + j * kShort));
    return points;
}

TEST(View, UntiltedViewOfAFlatSetLooksAlongItsNormal) {
    const Eigen::Matrix3d R = view_rotation(flat_grid(0.01), 0.0, 0.0);
    EXPECT_NEAR((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // Towards the camera along the normal, the long side across the image, the short one up.
    EXPECT_NEAR(std::abs(R.row(2).dot(kNormal)), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(R.row(0).dot(kLong)), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(R.row(1).dot(kShort)), 1.0, 1e-12);
    // Sign-fixed: the largest component of right and up is positive.
    for (int row : {0, 1}) {
        Eigen::Index i = 0;
        R.row(row).cwiseAbs().maxCoeff(&i);
        EXPECT_GT(R(row, i), 0.0) << row;
    }
}

TEST(View, TiltAndTurnRotateTheViewingDirectionByKnownAngles) {
    const std::vector<Eigen::Vector3d> points = flat_grid(0.01);
    const Eigen::Matrix3d R0 = view_rotation(points, 0.0, 0.0);
    const Eigen::Matrix3d R = view_rotation(points, 30.0, 20.0);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // toward = cos(turn) (cos(tilt) toward0 + sin(tilt) up0) + sin(turn) right0.
    const double tilt = 30.0 * kPi / 180.0, turn = 20.0 * kPi / 180.0;
    EXPECT_NEAR(R.row(2).dot(R0.row(2)), std::cos(turn) * std::cos(tilt), 1e-12);
    EXPECT_NEAR(R.row(2).dot(R0.row(1)), std::cos(turn) * std::sin(tilt), 1e-12);
    EXPECT_NEAR(R.row(2).dot(R0.row(0)), std::sin(turn), 1e-12);
    // The tilt keeps image up in the plane of toward0 and up0; the turn does not move it.
    EXPECT_NEAR(R.row(1).dot(R0.row(0)), 0.0, 1e-12);
    EXPECT_NEAR(R.row(1).dot(R0.row(1)), std::cos(tilt), 1e-12);
}

TEST(View, ProjectsToPixelsAndDepth) {
    View view;
    view.centre_world = {1, 2, 3};
    view.scale = 10.0;
    view.cx = 100.0;
    view.cy = 50.0;
    EXPECT_EQ(view.project({1, 2, 3}), Eigen::Vector3d(100, 50, 0));
    // Right is +u, up is -v (image rows grow downwards), towards the camera is nearer.
    EXPECT_EQ(view.project({1.5, 2, 3}), Eigen::Vector3d(105, 50, 0));
    EXPECT_EQ(view.project({1, 3, 3}), Eigen::Vector3d(100, 40, 0));
    EXPECT_EQ(view.project({1, 2, 4}), Eigen::Vector3d(100, 50, -1));
}

TEST(View, FitFillsTheFreeAreaOfThePanel) {
    // 2 m x 1 m in an 800 x 600 panel with 100 px on top and 30 px margins, supersampled 2x:
    // the free area is 740 x 470, so the width limits: 370 final px per metre.
    const ViewFrame frame{800, 600, 100.0, 30.0, 2};
    const View view = fit_view(Eigen::Matrix3d::Identity(), {{0, 0, 5}, {2, 1, 5}},
                               Eigen::Vector3d(0, 0, 1), frame);
    EXPECT_DOUBLE_EQ(view.scale, 740.0);
    const Eigen::Vector3d a = view.project({0, 0, 5}) / 2.0, b = view.project({2, 1, 5}) / 2.0;
    EXPECT_NEAR(a.x(), 30.0, 1e-9);   // left margin
    EXPECT_NEAR(b.x(), 770.0, 1e-9);  // right margin
    // Vertically centred in [100, 570]: 370 px tall from 150 to 520.
    EXPECT_NEAR(b.y(), 150.0, 1e-9);
    EXPECT_NEAR(a.y(), 520.0, 1e-9);
    // Depth is measured from the depth centre's plane: z = 5 is 4 m nearer than z = 1.
    EXPECT_NEAR(view.project({0, 0, 5}).z(), -4.0, 1e-12);
}

TEST(View, MedianSpacingOfAGridIsItsStep) {
    EXPECT_NEAR(median_spacing(flat_grid(0.01)), 0.01, 1e-12);
    EXPECT_NEAR(median_spacing(flat_grid(0.25)), 0.25, 1e-12);
    // Coincident points have no distinct neighbour.
    EXPECT_EQ(median_spacing({{1, 1, 1}, {1, 1, 1}}), 0.0);
}

}  // namespace
}  // namespace fcgrasp
