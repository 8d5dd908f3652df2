#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/remove_plane.hpp"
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

double counter(const StageReport& report, const std::string& name) {
    for (const auto& [key, value] : report.counters) {
        if (key == name) return value;
    }
    ADD_FAILURE() << "no counter " << name;
    return -1.0;
}

const Eigen::Vector3d kTableNormal = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
constexpr double kTableOffset = -0.05;

// A 40 x 40 table (1600 points, 0.5 mm noise) on the plane kTableNormal·x + kTableOffset = 0
// and a 500-point ball of radius 0.1 resting 0.05 m above it.
Cloud table_with_ball() {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0.0, 1.0);
    const Eigen::Vector3d u = kTableNormal.unitOrthogonal();
    const Eigen::Vector3d v = kTableNormal.cross(u);
    const Eigen::Vector3d on_plane = -kTableOffset * kTableNormal;
    Cloud c;
    for (int i = 0; i < 40; ++i) {
        for (int j = 0; j < 40; ++j) {
            c.positions.push_back(on_plane + 0.01 * (i - 20) * u + 0.01 * (j - 20) * v +
                                  0.0005 * g(rng) * kTableNormal);
        }
    }
    const Eigen::Vector3d centre = on_plane + 0.15 * kTableNormal;
    for (int i = 0; i < 500; ++i) {
        c.positions.push_back(centre + 0.1 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
    }
    c.width = static_cast<std::uint32_t>(c.size());
    return c;
}

TEST(RemovePlane, RemovesTheTableAndKeepsIt) {
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    const Cloud out = RemovePlane(p).run(table_with_ball(), report);
    EXPECT_EQ(out.size(), 500u);
    for (const Eigen::Vector3d& q : out.positions) {
        EXPECT_GT(kTableNormal.dot(q) + kTableOffset, 0.04);
    }
    ASSERT_TRUE(out.support_plane.has_value());
    const Plane& plane = *out.support_plane;
    EXPECT_EQ(plane.inliers.size(), 1600u);
    // No sensor origins: oriented toward +z, which is the table's upper side here.
    EXPECT_GT(plane.normal.dot(kTableNormal), std::cos(0.2 * M_PI / 180.0));
    EXPECT_NEAR(plane.offset, kTableOffset, 5e-4);
    EXPECT_EQ(counter(report, "plane_found"), 1.0);
    EXPECT_EQ(counter(report, "plane_inliers"), 1600.0);
    EXPECT_LE(counter(report, "ransac_iterations"), 1000.0);
}

TEST(RemovePlane, LargeSceneScoredOnADrawFindsEveryInlier) {
    // 60,000 table points (uniform noise within +-2 mm) and 20,000 clutter points at least
    // 2 cm above: more than the 16384 scoring points, so hypotheses are scored on a draw, and
    // the refit on all points must still find exactly the table.
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Eigen::Vector3d a = kTableNormal.unitOrthogonal();
    const Eigen::Vector3d b = kTableNormal.cross(a);
    const Eigen::Vector3d on_plane = -kTableOffset * kTableNormal;
    Cloud in;
    for (int i = 0; i < 80000; ++i) {
        const double height = i % 4 == 3 ? 0.02 + 0.3 * (u(rng) + 1.0) : 0.002 * u(rng);
        in.positions.push_back(on_plane + 0.5 * u(rng) * a + 0.5 * u(rng) * b +
                               height * kTableNormal);
    }
    in.width = static_cast<std::uint32_t>(in.size());
    RemovePlane::Params p;
    p.distance = 0.005;
    StageReport report;
    const Cloud out = RemovePlane(p).run(in, report);
    EXPECT_EQ(out.size(), 20000u);
    ASSERT_TRUE(out.support_plane.has_value());
    EXPECT_EQ(out.support_plane->inliers.size(), 60000u);
    EXPECT_GT(out.support_plane->normal.dot(kTableNormal), std::cos(0.1 * M_PI / 180.0));
    EXPECT_NEAR(out.support_plane->offset, kTableOffset, 2e-4);
    EXPECT_LT(counter(report, "ransac_iterations"), 100.0);
}

TEST(RemovePlane, OrientsTheNormalTowardTheSensors) {
    Cloud in = table_with_ball();
    in.sensor_origins.assign(in.size(), Eigen::Vector3d(0.0, 0.0, -2.0));  // below the table
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    const Cloud out = RemovePlane(p).run(in, report);
    ASSERT_TRUE(out.support_plane.has_value());
    EXPECT_LT(out.support_plane->normal.dot(kTableNormal), -0.999);
    EXPECT_NEAR(out.support_plane->offset, -kTableOffset, 5e-4);
    EXPECT_EQ(out.sensor_origins.size(), out.size());
}

TEST(RemovePlane, DeterministicForASeed) {
    RemovePlane::Params p;
    p.distance = 0.003;
    p.seed = 42;
    StageReport a_report, b_report;
    const Cloud a = RemovePlane(p).run(table_with_ball(), a_report);
    const Cloud b = RemovePlane(p).run(table_with_ball(), b_report);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.support_plane->normal, b.support_plane->normal);
    EXPECT_EQ(a_report.counters, b_report.counters);
}

TEST(RemovePlane, NoPlaneIsCountedAndKeepsEveryPoint) {
    Cloud ball = table_with_ball();
    ball.positions.erase(ball.positions.begin(), ball.positions.begin() + 1600);
    ball.width = 500;
    RemovePlane::Params p;
    p.distance = 0.001;
    p.min_inliers = 100;
    StageReport report;
    const Cloud out = RemovePlane(p).run(ball, report);
    EXPECT_EQ(out.positions, ball.positions);
    EXPECT_FALSE(out.support_plane.has_value());
    EXPECT_EQ(counter(report, "plane_found"), 0.0);
    EXPECT_LT(counter(report, "plane_inliers"), 100.0);
}

TEST(RemovePlane, OrganisedInputDropsHoles) {
    Cloud in = table_with_ball();
    in.width = 42;
    in.height = 50;
    in.positions[1700].setConstant(std::numeric_limits<double>::quiet_NaN());
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    const Cloud out = RemovePlane(p).run(in, report);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(out.size(), 499u);
    EXPECT_EQ(counter(report, "non_finite_dropped"), 1.0);
}

TEST(RemovePlane, RemovingEveryPointIsAnError) {
    Cloud table = table_with_ball();
    table.positions.resize(1600);
    table.width = 1600;
    RemovePlane::Params p;
    p.distance = 0.01;
    StageReport report;
    expect_input_error([&] { RemovePlane(p).run(table, report); },
                       "remove_plane: removed every point (1600 in): every point is within "
                       "distance = 0.01 m of the plane; lower distance");
}

TEST(RemovePlane, ValidateRejectsEachRule) {
    RemovePlane::Params p;
    p.distance = 0.0;
    expect_input_error([&] { RemovePlane{p}; },
                       "remove_plane: distance = 0 must be finite and > 0");
    p = RemovePlane::Params{};
    p.max_iterations = 0;
    expect_input_error([&] { RemovePlane{p}; }, "remove_plane: max_iterations = 0 must be >= 1");
    p = RemovePlane::Params{};
    p.min_inliers = 2;
    expect_input_error([&] { RemovePlane{p}; }, "remove_plane: min_inliers = 2 must be >= 3");
}

}  // namespace
}  // namespace fcgrasp
