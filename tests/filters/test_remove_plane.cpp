#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/remove_plane.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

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
// and a 500-point ball of radius 0.1 resting 0.05 m above it (drawn in double, stored as float).
Cloud table_with_ball() {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0.0, 1.0);
    const Eigen::Vector3d u = kTableNormal.unitOrthogonal();
    const Eigen::Vector3d v = kTableNormal.cross(u);
    const Eigen::Vector3d on_plane = -kTableOffset * kTableNormal;
    Cloud c;
    for (int i = 0; i < 40; ++i) {
        for (int j = 0; j < 40; ++j) {
            const Eigen::Vector3d p = on_plane + 0.01 * (i - 20) * u + 0.01 * (j - 20) * v +
                                      0.0005 * g(rng) * kTableNormal;
            c.positions.push_back(p.cast<float>());
        }
    }
    const Eigen::Vector3d centre = on_plane + 0.15 * kTableNormal;
    for (int i = 0; i < 500; ++i) {
        const Eigen::Vector3d p =
            centre + 0.1 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        c.positions.push_back(p.cast<float>());
    }
    return c;
}

Sensor sensor_at(const Eigen::Vector3d& origin) {
    Sensor s;
    s.T_world_sensor.translation() = origin;
    return s;
}

TEST(RemovePlane, RemovesTheTableAndKeepsIt) {
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    PipelineContext context;
    const Cloud out = RemovePlane(p).run(table_with_ball(), context, report);
    EXPECT_EQ(out.size(), 500u);
    for (const Eigen::Vector3f& q : out.positions) {
        EXPECT_GT(kTableNormal.dot(q.cast<double>()) + kTableOffset, 0.04);
    }
    ASSERT_TRUE(context.support_plane.has_value());
    const Plane& plane = *context.support_plane;
    EXPECT_EQ(plane.inliers.size(), 1600u);
    // No sensors: oriented toward +z, which is the table's upper side here.
    EXPECT_GT(plane.normal.dot(kTableNormal), std::cos(0.2 * M_PI / 180.0));
    EXPECT_NEAR(plane.offset, kTableOffset, 5e-4);
    for (const Eigen::Vector3f& q : plane.inliers) {
        EXPECT_LE(std::abs(plane.normal.dot(q.cast<double>()) + plane.offset), 0.003 + 1e-6);
    }
    EXPECT_EQ(counter(report, "plane_found"), 1.0);
    EXPECT_EQ(counter(report, "plane_inliers"), 1600.0);
    EXPECT_LE(counter(report, "ransac_iterations"), 1000.0);
}

TEST(RemovePlane, ContractSelectsAndAddsTheSupportPlane) {
    const StageContract c = RemovePlane(RemovePlane::Params{}).contract();
    EXPECT_TRUE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, static_cast<std::uint32_t>(kContextSupportPlane));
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
        const Eigen::Vector3d q =
            on_plane + 0.5 * u(rng) * a + 0.5 * u(rng) * b + height * kTableNormal;
        in.positions.push_back(q.cast<float>());
    }
    RemovePlane::Params p;
    p.distance = 0.005;
    StageReport report;
    PipelineContext context;
    const Cloud out = RemovePlane(p).run(in, context, report);
    EXPECT_EQ(out.size(), 20000u);
    ASSERT_TRUE(context.support_plane.has_value());
    EXPECT_EQ(context.support_plane->inliers.size(), 60000u);
    EXPECT_GT(context.support_plane->normal.dot(kTableNormal), std::cos(0.1 * M_PI / 180.0));
    EXPECT_NEAR(context.support_plane->offset, kTableOffset, 2e-4);
    EXPECT_LT(counter(report, "ransac_iterations"), 100.0);
}

TEST(RemovePlane, OrientsTheNormalTowardTheSensors) {
    Cloud in = table_with_ball();
    in.sensors = {sensor_at(Eigen::Vector3d(0.0, 0.0, -2.0))};  // below the table
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    PipelineContext context;
    const Cloud out = RemovePlane(p).run(in, context, report);
    ASSERT_TRUE(context.support_plane.has_value());
    EXPECT_LT(context.support_plane->normal.dot(kTableNormal), -0.999);
    EXPECT_NEAR(context.support_plane->offset, -kTableOffset, 5e-4);
    ASSERT_EQ(out.sensors.size(), 1u);
    EXPECT_TRUE(out.sensor_ids.empty());

    // Two sensors: the side is that of the mean over the points of their sensor's position.
    // 1700 points see a sensor 1 m above the table and 400 one 5 m below: the mean is
    // (1700 - 2000) / 2100 m, below the table.
    in.sensors = {sensor_at(Eigen::Vector3d(0.0, 0.0, 1.0)),
                  sensor_at(Eigen::Vector3d(0.0, 0.0, -5.0))};
    in.sensor_ids.assign(in.size(), 0);
    for (std::size_t i = 0; i < 400; ++i) in.sensor_ids[5 * i] = 1;
    PipelineContext below;
    RemovePlane(p).run(in, below, report);
    ASSERT_TRUE(below.support_plane.has_value());
    EXPECT_LT(below.support_plane->normal.dot(kTableNormal), -0.999);
    // 200 points below instead: the mean is (1900 - 1000) / 2100 m, above.
    for (std::size_t i = 0; i < 400; i += 2) in.sensor_ids[5 * i] = 0;
    PipelineContext above;
    RemovePlane(p).run(in, above, report);
    ASSERT_TRUE(above.support_plane.has_value());
    EXPECT_GT(above.support_plane->normal.dot(kTableNormal), 0.999);
}

TEST(RemovePlane, SelectionCarriesEveryPerPointArray) {
    // The ball (input points 1600 ..) is kept with its normals, sensor ids and named fields.
    Cloud in = table_with_ball();
    std::vector<float> tag;
    for (std::size_t i = 0; i < in.size(); ++i) {
        in.normals.push_back(Eigen::Vector3f(1.0f, static_cast<float>(i), 0.0f).normalized());
        in.sensor_ids.push_back(static_cast<std::uint16_t>(i % 3));
        tag.push_back(static_cast<float>(i));
    }
    in.fields.push_back({"tag", tag});
    for (int s = 0; s < 3; ++s) in.sensors.push_back(sensor_at(Eigen::Vector3d(s, 0.0, 2.0)));
    RemovePlane::Params p;
    p.distance = 0.003;
    StageReport report;
    const Cloud out = RemovePlane(p).run(in, report);
    ASSERT_EQ(out.size(), 500u);
    ASSERT_EQ(out.normals.size(), 500u);
    ASSERT_EQ(out.sensor_ids.size(), 500u);
    ASSERT_EQ(out.sensors.size(), 3u);
    ASSERT_NE(out.field("tag"), nullptr);
    ASSERT_EQ(out.field("tag")->size(), 500u);
    for (std::size_t j = 0; j < out.size(); ++j) {
        const std::size_t i = 1600 + j;  // input order is kept
        EXPECT_EQ((*out.field("tag"))[j], static_cast<float>(i));
        EXPECT_EQ(out.positions[j], in.positions[i]);
        EXPECT_EQ(out.normals[j], in.normals[i]);
        EXPECT_EQ(out.sensor_of(j).origin(), Eigen::Vector3d(i % 3, 0.0, 2.0));
    }
}

TEST(RemovePlane, DeterministicForASeed) {
    RemovePlane::Params p;
    p.distance = 0.003;
    p.seed = 42;
    StageReport a_report, b_report;
    PipelineContext a_context, b_context;
    const Cloud a = RemovePlane(p).run(table_with_ball(), a_context, a_report);
    const Cloud b = RemovePlane(p).run(table_with_ball(), b_context, b_report);
    EXPECT_EQ(a.positions, b.positions);
    ASSERT_TRUE(a_context.support_plane.has_value());
    ASSERT_TRUE(b_context.support_plane.has_value());
    EXPECT_EQ(a_context.support_plane->normal, b_context.support_plane->normal);
    EXPECT_EQ(a_context.support_plane->offset, b_context.support_plane->offset);
    EXPECT_EQ(a_report.counters, b_report.counters);
}

TEST(RemovePlane, NoPlaneIsCountedAndKeepsEveryPoint) {
    Cloud ball = table_with_ball();
    ball.positions.erase(ball.positions.begin(), ball.positions.begin() + 1600);
    RemovePlane::Params p;
    p.distance = 0.001;
    p.min_inliers = 100;
    StageReport report;
    PipelineContext context;
    const Cloud out = RemovePlane(p).run(ball, context, report);
    EXPECT_EQ(out.positions, ball.positions);
    EXPECT_FALSE(context.support_plane.has_value());
    EXPECT_EQ(counter(report, "plane_found"), 0.0);
    EXPECT_LT(counter(report, "plane_inliers"), 100.0);

    // A plane already in the context (an earlier remove_plane) is left as it was.
    Plane earlier;
    earlier.offset = 0.25;
    earlier.inliers = {Eigen::Vector3f(1.0f, 2.0f, 3.0f)};
    context.support_plane = earlier;
    RemovePlane(p).run(ball, context, report);
    ASSERT_TRUE(context.support_plane.has_value());
    EXPECT_EQ(context.support_plane->offset, 0.25);
    EXPECT_EQ(context.support_plane->inliers, earlier.inliers);
}

TEST(RemovePlane, RemovingEveryPointIsAnError) {
    Cloud table = table_with_ball();
    table.positions.resize(1600);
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
