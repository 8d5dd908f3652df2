#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "filters/depth_range.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

void expect_input_error(const std::function<void()>& f, const std::string& what) {
    try {
        f();
        ADD_FAILURE() << "no InputError, expected: " << what;
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), what);
    }
}

// Points at ranges 0.25, 0.5, ..., 3 m from two sensors, along different directions.
Cloud rays() {
    Cloud c;
    const Eigen::Vector3d origins[2] = {{0, 0, 1}, {1, -1, 0.5}};
    const Eigen::Vector3d directions[2] = {Eigen::Vector3d(0, 0.6, -0.8),
                                           Eigen::Vector3d(-1, 1, 0).normalized()};
    for (int s = 0; s < 2; ++s) {
        for (int i = 1; i <= 12; ++i) {
            c.positions.push_back(origins[s] + 0.25 * i * directions[s]);
            c.sensor_origins.push_back(origins[s]);
        }
    }
    c.width = static_cast<std::uint32_t>(c.size());
    return c;
}

TEST(DepthRange, KeepsTheClosedRangeFromEachSensor) {
    DepthRange::Params p;
    p.min = 0.7;
    p.max = 2.1;
    StageReport report;
    const Cloud out = DepthRange(p).run(rays(), report);
    ASSERT_EQ(out.size(), 2u * 6u);  // ranges 0.75 .. 2.0 per sensor
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double range = (out.positions[i] - out.sensor_origins[i]).norm();
        EXPECT_GE(range, 0.7);
        EXPECT_LE(range, 2.1);
    }
    ASSERT_EQ(report.counters.size(), 3u);
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("near_dropped", 4.0)));
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("far_dropped", 8.0)));
}

TEST(DepthRange, DropsNonFiniteAndOrganisation) {
    Cloud in = rays();
    in.width = 6;
    in.height = 4;
    in.positions[3].setConstant(std::numeric_limits<double>::quiet_NaN());
    DepthRange::Params p;
    p.min = 0.0;
    p.max = 10.0;
    StageReport report;
    const Cloud out = DepthRange(p).run(in, report);
    EXPECT_EQ(out.size(), 23u);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(out.width, 23u);
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("non_finite_dropped", 1.0)));
}

TEST(DepthRange, NeedsSensorOrigins) {
    Cloud in = rays();
    in.sensor_origins.clear();
    StageReport report;
    EXPECT_EQ(DepthRange::contract().needs, static_cast<std::uint32_t>(kFieldSensorOrigins));
    expect_input_error([&] { DepthRange(DepthRange::Params{}).run(in, report); },
                       "depth_range: input has no sensor origins; the range is measured from "
                       "each point's sensor origin");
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
