#include <gtest/gtest.h>
#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/estimate_normals.hpp"
#include "filters/stages_common.hpp"
#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

const Eigen::Vector3d kPlaneNormal = Eigen::Vector3d(0.3, -0.4, 0.866).normalized();

Cloud random_plane(int n) {
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(-0.2, 0.2);
    const Eigen::Vector3d a = kPlaneNormal.unitOrthogonal();
    const Eigen::Vector3d b = kPlaneNormal.cross(a);
    Cloud c;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d p = Eigen::Vector3d(0.1, 0.2, 0.3) + u(rng) * a + u(rng) * b;
        c.positions.push_back(p.cast<float>());
    }
    return c;
}

// Fibonacci sphere of radius 0.1 m about `centre`: near-uniform, so every neighbourhood is good.
Cloud fibonacci_sphere(int n, const Eigen::Vector3d& centre) {
    Cloud c;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - 2.0 * (i + 0.5) / n;
        const double r = std::sqrt(1.0 - z * z);
        const Eigen::Vector3d d(r * std::cos(golden * i), r * std::sin(golden * i), z);
        c.positions.push_back((centre + 0.1 * d).cast<float>());
    }
    return c;
}

TEST(EstimateNormals, PlaneNormalsAreThePlaneNormal) {
    Cloud in = random_plane(2000);
    in.normals.assign(in.size(), Eigen::Vector3f::UnitX());
    in.normals_inward = true;
    StageReport report;
    const Cloud out = EstimateNormals(EstimateNormals::Params{}).run(in, report);
    ASSERT_EQ(out.size(), 2000u);
    EXPECT_FALSE(out.normals_inward);
    // Float32 points and normals: unit length to float rounding, the plane to about 1e-6.
    for (const Eigen::Vector3f& n : out.normals) {
        EXPECT_NEAR(n.norm(), 1.0f, 1e-6f);
        EXPECT_NEAR(std::abs(n.cast<double>().dot(kPlaneNormal)), 1.0, 1e-6);
    }
}

TEST(EstimateNormals, SphereNormalsAreRadial) {
    const Eigen::Vector3d centre(0.5, -0.2, 0.3);
    const Cloud in = fibonacci_sphere(2000, centre);
    for (const double radius : {0.0, 0.015}) {
        EstimateNormals::Params p;
        p.radius = radius;
        StageReport report;
        const Cloud out = EstimateNormals(p).run(in, report);
        ASSERT_EQ(out.size(), 2000u) << "radius " << radius;
        for (std::size_t i = 0; i < out.size(); ++i) {
            const Eigen::Vector3d radial = (out.positions[i].cast<double>() - centre).normalized();
            EXPECT_GT(std::abs(out.normals[i].cast<double>().dot(radial)),
                      std::cos(2.0 * M_PI / 180.0));
        }
    }
}

TEST(EstimateNormals, SameNormalsAsPcl) {
    std::mt19937_64 rng(23);
    std::normal_distribution<double> g(0.0, 1.0);
    Cloud in;
    // A wavy sheet with noise: curved, so neighbourhoods differ, but well conditioned.
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    for (int i = 0; i < 3000; ++i) {
        const double x = u(rng), y = u(rng);
        const Eigen::Vector3d p(x, y, 0.02 * std::sin(30 * x) * std::cos(20 * y) + 0.0005 * g(rng));
        in.positions.push_back(p.cast<float>());
    }
    EstimateNormals::Params p;
    p.k = 15;
    StageReport report;
    const Cloud out = EstimateNormals(p).run(in, report);
    ASSERT_EQ(out.size(), in.size());

    const auto xyz = to_pcl_xyz(in.positions);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> oracle;
    oracle.setInputCloud(xyz);
    oracle.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    oracle.setKSearch(15);
    pcl::PointCloud<pcl::Normal> expected;
    oracle.compute(expected);
    ASSERT_EQ(expected.size(), in.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const Eigen::Vector3d e(expected[i].normal_x, expected[i].normal_y, expected[i].normal_z);
        EXPECT_NEAR(std::abs(out.normals[i].cast<double>().dot(e)), 1.0, 1e-5) << "point " << i;
    }
    // The surface variation is PCL's `curvature`: λ0 / (λ0 + λ1 + λ2) of the same covariance.
    const std::vector<float>* variation = out.field(kSurfaceVariationField);
    ASSERT_NE(variation, nullptr);
    for (std::size_t i = 0; i < out.size(); ++i)
        EXPECT_NEAR((*variation)[i], expected[i].curvature, 1e-5 + 1e-3 * expected[i].curvature)
            << "point " << i;
}

// Issue 10: the surface variation tells an edge from a face. Two perpendicular faces on a 2 mm
// grid: along their crease it is far above grasp.max_surface_variation's default, on the faces
// away from it 0.
TEST(EstimateNormals, SurfaceVariationMarksEdges) {
    Cloud in;
    for (int i = 0; i < 30; ++i)
        for (int j = 0; j < 30; ++j) {
            in.positions.emplace_back(0.002f * i, 0.002f * j, 0.0f);             // z = 0, x >= 0
            if (i > 0) in.positions.emplace_back(0.0f, 0.002f * j, 0.002f * i);  // x = 0, z > 0
        }
    EstimateNormals::Params p;
    p.k = 20;
    StageReport report;
    const Cloud out = EstimateNormals(p).run(in, report);
    const std::vector<float>& v = *out.field(kSurfaceVariationField);
    for (std::size_t i = 0; i < out.size(); ++i) {
        const Eigen::Vector3f& q = out.positions[i];
        if (q.y() < 0.01f || q.y() > 0.048f) continue;  // away from the open ends
        if (q.x() + q.z() < 1e-6f) {
            EXPECT_GT(v[i], HandParams::kDefaultMaxSurfaceVariation) << q.transpose();
        } else if (q.x() + q.z() > 0.012f) {
            EXPECT_LT(v[i], 1e-6f) << q.transpose();
        }
    }
}

TEST(EstimateNormals, SparsePointsAreDroppedAndCounted) {
    Cloud in = random_plane(2000);
    in.positions.emplace_back(5.0f, 5.0f, 5.0f);
    in.positions.emplace_back(5.0f, 5.0f, 5.001f);
    EstimateNormals::Params p;
    p.radius = 0.03;
    StageReport report;
    const Cloud out = EstimateNormals(p).run(in, report);
    EXPECT_EQ(out.size(), 2000u);
    EXPECT_EQ(report.counters[0],
              (std::pair<std::string, double>("too_few_neighbors_dropped", 2.0)));
}

TEST(EstimateNormals, CollinearNeighbourhoodsAreDegenerate) {
    Cloud in;
    for (int i = 0; i < 50; ++i) in.positions.emplace_back(0.25f * i, 0.5f * i, 0.0f);
    StageReport report;
    expect_input_error([&] { EstimateNormals(EstimateNormals::Params{}).run(in, report); },
                       "estimate_normals: removed every point (50 in): every neighbourhood of k "
                       "= 20 points is collinear; raise k");
    EstimateNormals::Params p;
    p.radius = 0.1;
    expect_input_error([&] { EstimateNormals(p).run(in, report); },
                       "estimate_normals: removed every point (50 in): no point has 3 "
                       "neighbours spanning a plane within radius = 0.1 m; raise radius");
}

TEST(EstimateNormals, SelectionKeepsFieldsOfTheKeptPoints) {
    // Two isolated points are dropped in radius mode; the sensor ids and a named field of the
    // others follow them.
    Cloud in = random_plane(300);
    in.positions.emplace_back(5.0f, 5.0f, 5.0f);
    in.positions.emplace_back(-5.0f, 5.0f, 5.0f);
    std::vector<float> tag(in.size());
    for (std::size_t i = 0; i < tag.size(); ++i) tag[i] = static_cast<float>(i);
    in.fields.push_back({"tag", tag});
    in.sensors.resize(2);
    in.sensor_ids.assign(in.size(), 0);
    in.sensor_ids[7] = 1;
    EstimateNormals::Params p;
    p.radius = 0.1;
    StageReport report;
    const Cloud out = EstimateNormals(p).run(in, report);
    ASSERT_EQ(out.size(), 300u);
    ASSERT_EQ(out.normals.size(), 300u);
    ASSERT_EQ(out.sensor_ids.size(), 300u);
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ((*out.field("tag"))[i], static_cast<float>(i));
        EXPECT_EQ(out.sensor_ids[i], i == 7 ? 1 : 0);
    }
    const StageContract c = EstimateNormals(p).contract();
    EXPECT_EQ(c.makes, static_cast<std::uint32_t>(kFieldNormals));
    EXPECT_EQ(c.removes, static_cast<std::uint32_t>(kFieldInwardNormals));
    EXPECT_TRUE(c.selects);
}

TEST(EstimateNormals, NeedsKPoints) {
    StageReport report;
    expect_input_error(
        [&] { EstimateNormals(EstimateNormals::Params{}).run(random_plane(19), report); },
        "estimate_normals: k = 20 needs at least 20 points, the input has 19; lower k");
}

TEST(EstimateNormals, ValidateRejectsEachRule) {
    EstimateNormals::Params p;
    p.k = 2;
    expect_input_error([&] { EstimateNormals{p}; }, "estimate_normals: k = 2 must be >= 3");
    p = EstimateNormals::Params{};
    p.radius = -0.01;
    expect_input_error([&] { EstimateNormals{p}; },
                       "estimate_normals: radius = -0.01 must be finite and >= 0 (0 = use k)");
}

}  // namespace
}  // namespace fcgrasp
