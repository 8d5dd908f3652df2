#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "filters/depth_range.hpp"
#include "grasp/error.hpp"
#include "pipeline/sources/depth.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// Points at ranges 0.25, 0.5, ..., 3 m from two sensors (positions only), along different
// directions.
Cloud rays() {
    Cloud c;
    const Eigen::Vector3d origins[2] = {{0, 0, 1}, {1, -1, 0.5}};
    const Eigen::Vector3d directions[2] = {Eigen::Vector3d(0, 0.6, -0.8),
                                           Eigen::Vector3d(-1, 1, 0).normalized()};
    for (int s = 0; s < 2; ++s) {
        Sensor sensor;
        sensor.T_world_sensor.translation() = origins[s];
        c.sensors.push_back(sensor);
        for (int i = 1; i <= 12; ++i) {
            c.positions.push_back((origins[s] + 0.25 * i * directions[s]).cast<float>());
            c.sensor_ids.push_back(static_cast<std::uint16_t>(s));
        }
    }
    return c;
}

TEST(DepthRange, KeepsTheClosedRangeFromEachSensor) {
    DepthRange::Params p;
    p.min = 0.7;
    p.max = 2.1;
    StageReport report;
    const Cloud out = DepthRange(p).run(rays(), report);
    ASSERT_EQ(out.size(), 2u * 6u);  // ranges 0.75 .. 2.0 per sensor
    ASSERT_EQ(out.sensor_ids.size(), out.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double range = (out.positions[i].cast<double>() - out.sensor_of(i).origin()).norm();
        EXPECT_GE(range, 0.7);
        EXPECT_LE(range, 2.1);
    }
    ASSERT_EQ(report.counters.size(), 3u);
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("near_dropped", 4.0)));
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("far_dropped", 8.0)));
    // No sensor axes: the Euclidean range is used, and the report says so.
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("along_optical_axis", 0.0)));
}

// A camera at (0.5, 0, 1) looking down (-z). Depth along the axis / Euclidean range:
// A = o + 1.0 a: 1.0 / 1.0; B = o + 1.4 a + 0.8 x: 1.4 / sqrt(1.4^2 + 0.8^2) = 1.612;
// C = o + 1.6 a: 1.6 / 1.6; D = o + 0.2 a + 0.5 x: 0.2 / sqrt(0.2^2 + 0.5^2) = 0.539.
Cloud camera_points() {
    const Eigen::Vector3f o(0.5f, 0.0f, 1.0f), a(0.0f, 0.0f, -1.0f), x = Eigen::Vector3f::UnitX();
    Cloud c;
    c.positions = {o + 1.0f * a, o + 1.4f * a + 0.8f * x, o + 1.6f * a, o + 0.2f * a + 0.5f * x};
    Sensor camera;
    // Camera +z along a = -z: a half turn about x.
    camera.T_world_sensor =
        Eigen::Translation3d(o.cast<double>()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
    camera.has_axis = true;
    c.sensors.push_back(camera);
    return c;
}

TEST(DepthRange, UsesZAlongTheOpticalAxisWhenAxesAreKnown) {
    DepthRange::Params p;
    p.min = 0.3;
    p.max = 1.5;
    const Cloud in = camera_points();
    StageReport report;
    const Cloud out = DepthRange(p).run(in, report);
    // B is kept although its range (1.612) exceeds max: its z depth is 1.4. D (z = 0.2) is near.
    ASSERT_EQ(out.size(), 2u);
    EXPECT_EQ(out.positions[0], in.positions[0]);
    EXPECT_EQ(out.positions[1], in.positions[1]);
    EXPECT_LT((out.sensors[0].axis() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
    EXPECT_TRUE(out.sensor_ids.empty());
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("near_dropped", 1.0)));
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("far_dropped", 1.0)));
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("along_optical_axis", 1.0)));
}

TEST(DepthRange, FallsBackToTheRangeWithoutAxes) {
    DepthRange::Params p;
    p.min = 0.3;
    p.max = 1.5;
    Cloud in = camera_points();
    in.sensors[0].has_axis = false;
    StageReport report;
    const Cloud out = DepthRange(p).run(in, report);
    // Ranges 1.0, 1.612, 1.6, 0.539: A and D are kept.
    ASSERT_EQ(out.size(), 2u);
    EXPECT_EQ(out.positions[0], in.positions[0]);
    EXPECT_EQ(out.positions[1], in.positions[3]);
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("far_dropped", 2.0)));
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("along_optical_axis", 0.0)));
}

TEST(DepthRange, KinectFrameKeepsThePixelsWhoseDepthIsInRange) {
    // The real Kinect frame from a posed camera: the depth source gives sensor axes, so the
    // kept points are exactly the pixels whose raw depth (whole millimetres) is in
    // [0.3005, 1.4995] m, whatever the pose.
    const std::string path = std::string(FCGRASP_SOURCE_DIR) +
                             "/tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff";
    const cv::Mat depth = cv::imread(path, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1);
    std::size_t expected = 0;
    for (int v = 0; v < depth.rows; ++v) {
        for (int u = 0; u < depth.cols; ++u) {
            const int d = depth.at<std::uint16_t>(v, u);
            if (d >= 301 && d <= 1499) ++expected;
        }
    }
    const Eigen::Isometry3d T =
        Eigen::Translation3d(0.2, -0.4, 1.1) *
        Eigen::AngleAxisd(2.0, Eigen::Vector3d(1.0, -0.5, 0.3).normalized());
    const Cloud cloud =
        depth_to_cloud(path, Intrinsics{525.0, 525.0, 320.0, 240.0}, 0.001, std::nullopt, T);
    ASSERT_EQ(cloud.sensors.size(), 1u);
    ASSERT_TRUE(cloud.sensors[0].has_axis);
    EXPECT_LT((cloud.sensors[0].axis() - T.linear().col(2)).norm(), 1e-15);
    DepthRange::Params p;
    p.min = 0.3005;
    p.max = 1.4995;
    StageReport report;
    const Cloud out = DepthRange(p).run(cloud, report);
    EXPECT_GT(expected, 100000u);
    EXPECT_EQ(out.size(), expected);
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("along_optical_axis", 1.0)));

    // The same range applied at the pixel (what the runner does for a leading depth_range on a
    // depth source) gives the same points in the same order, and counts what it cut.
    DepthCut cut;
    cut.min_m = p.min;
    cut.max_m = p.max;
    const Cloud at_pixel =
        depth_to_cloud(path, Intrinsics{525.0, 525.0, 320.0, 240.0}, 0.001, std::nullopt, T, &cut);
    ASSERT_EQ(at_pixel.size(), out.size());
    EXPECT_EQ(at_pixel.positions, out.positions);
    EXPECT_EQ(static_cast<double>(cut.near), report.counters[0].second);
    EXPECT_EQ(static_cast<double>(cut.far), report.counters[1].second);
}

TEST(DepthRange, NeedsSensors) {
    Cloud in = rays();
    in.sensors.clear();
    in.sensor_ids.clear();
    StageReport report;
    const StageContract c = DepthRange(DepthRange::Params{}).contract();
    EXPECT_EQ(c.needs, static_cast<std::uint32_t>(kFieldSensors));
    EXPECT_TRUE(c.selects);
    expect_input_error([&] { DepthRange(DepthRange::Params{}).run(in, report); },
                       "depth_range: input has no sensors; the range is measured from each "
                       "point's sensor (give the source a pose or VIEWPOINT, or use crop_box)");
}

TEST(DepthRange, RemovingEveryPointIsAnError) {
    DepthRange::Params p;
    p.min = 5.0;
    p.max = 6.0;
    StageReport report;
    expect_input_error([&] { DepthRange(p).run(rays(), report); },
                       "depth_range: removed every point (24 in): 24 nearer than min = 5, 0 "
                       "farther than max = 6 (metres from the sensor origin)");
}

TEST(DepthRange, RemovingEveryPointAlongTheAxisIsAnError) {
    DepthRange::Params p;
    p.min = 2.0;
    p.max = 3.0;
    StageReport report;
    expect_input_error([&] { DepthRange(p).run(camera_points(), report); },
                       "depth_range: removed every point (4 in): 4 nearer than min = 2, 0 farther "
                       "than max = 3 (metres along the optical axis)");
}

TEST(DepthRange, ValidateRejectsEachRule) {
    DepthRange::Params p;
    p.min = -0.1;
    expect_input_error([&] { DepthRange{p}; }, "depth_range: min = -0.1 must be >= 0");
    p = DepthRange::Params{};
    p.max = 0.1;
    expect_input_error([&] { DepthRange{p}; },
                       "depth_range: max = 0.1 must be finite and > min = 0.1");
    p.max = std::numeric_limits<double>::infinity();
    expect_input_error([&] { DepthRange{p}; },
                       "depth_range: max = inf must be finite and > min = 0.1");
}

}  // namespace
}  // namespace fcgrasp
