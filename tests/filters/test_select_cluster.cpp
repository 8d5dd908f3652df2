#include <gtest/gtest.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/select_cluster.hpp"
#include "filters/stages_common.hpp"
#include "geometry/render_depth.hpp"
#include "geometry/table_scene.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// Dense spheres of 1 cm radius at least 0.3 m apart: A (200 points) at x = 0, B (300) at x = 0.3
// and C (5) at x = 0.6, interleaved in input order (drawn in double, stored as float).
Cloud three_blobs() {
    std::mt19937_64 rng(9);
    std::normal_distribution<double> g(0.0, 1.0);
    const int sizes[3] = {200, 300, 5};
    Cloud c;
    for (int i = 0; i < 300; ++i) {
        for (int b = 0; b < 3; ++b) {
            if (i >= sizes[b]) continue;
            const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
            const Eigen::Vector3d q = Eigen::Vector3d(0.3 * b, 0, 0) + (b == 2 ? 0.002 : 0.01) * d;
            c.positions.push_back(q.cast<float>());
            c.normals.push_back(d.cast<float>());
        }
    }
    return c;
}

TEST(SelectCluster, KeepsTheLargest) {
    const Cloud in = three_blobs();
    StageReport report;
    const Cloud out = SelectCluster(SelectCluster::Params{}).run(in, report);
    ASSERT_EQ(out.size(), 300u);
    for (const Eigen::Vector3f& p : out.positions) EXPECT_NEAR(p.x(), 0.3, 0.011);
    EXPECT_EQ(out.normals.size(), 300u);
    ASSERT_EQ(report.counters.size(), 4u);
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("clusters", 2.0)));
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("small_clusters_ignored", 1.0)));
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("kept_cluster_size", 300.0)));
    EXPECT_EQ(report.counters[3].first, "convex_parts");
}

/// The points a camera at the origin looking along +z sees of `mesh` (camera frame, metres):
/// the depth image of render_depth back-projected.
Cloud seen_from_origin(const TriangleMesh& mesh, const Eigen::Isometry3d& T_world_camera) {
    const CameraIntrinsics k;
    const std::vector<float> z = render_depth(mesh, k, T_world_camera);
    Cloud c;
    for (std::uint32_t v = 0; v < k.height; ++v)
        for (std::uint32_t u = 0; u < k.width; ++u) {
            const float d = z[v * k.width + u];
            if (!(d > 0.0f)) continue;
            c.positions.emplace_back(static_cast<float>((u - k.cx) / k.fx) * d,
                                     static_cast<float>((v - k.cy) / k.fy) * d, d);
        }
    return c;
}

/// A warning note of the report, or "".
std::string warning_of(const StageReport& report) {
    for (const auto& [key, text] : report.notes)
        if (key == "warning") return text;
    return "";
}

// Issue 10: a cluster of several objects touching (a tall box and a low one turned against its
// side: the low box's top and front meet the tall box's side at concave creases) is kept, with a
// warning; one box alone is one locally convex part, without one.
TEST(SelectCluster, WarnsWhenTheClusterIsSeveralObjectsTouching) {
    const Eigen::Isometry3d camera = look_at({0.1, -0.45, 0.35}, {0.02, 0, 0.05});
    TriangleMesh two = box_mesh({0.08, 0.08, 0.14});
    const TriangleMesh low = box_mesh({0.07, 0.07, 0.06}, 0.4);
    const auto base = static_cast<std::uint32_t>(two.vertices.size());
    for (const Eigen::Vector3d& p : low.vertices)
        two.vertices.push_back(p + Eigen::Vector3d(0.085, 0.03, 0));
    for (const auto& f : low.faces) two.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    StageReport touching;
    const Cloud kept =
        SelectCluster(SelectCluster::Params{}).run(seen_from_origin(two, camera), touching);
    EXPECT_GT(kept.size(), 1000u);
    const std::string warning = warning_of(touching);
    EXPECT_NE(warning.find("several objects touching"), std::string::npos) << warning;
    EXPECT_GE(touching.counters.back().second, 2.0);

    StageReport alone;
    (void)SelectCluster(SelectCluster::Params{})
        .run(seen_from_origin(box_mesh({0.08, 0.08, 0.14}), camera), alone);
    EXPECT_EQ(warning_of(alone), "");
    EXPECT_EQ(alone.counters.back(), (std::pair<std::string, double>("convex_parts", 1.0)));

    SelectCluster::Params off;
    off.warn_touching = false;
    StageReport quiet;
    (void)SelectCluster(off).run(seen_from_origin(two, camera), quiet);
    EXPECT_EQ(warning_of(quiet), "");
    EXPECT_EQ(quiet.counters.back().first, "kept_cluster_size");
}

TEST(SelectCluster, SelectionCarriesEveryPerPointArray) {
    // three_blobs with a sensor per blob (sensor b at (b, 0, 2)) and a "tag" field holding each
    // point's input index: B is kept with its normals, sensor ids and tags, in input order.
    Cloud in = three_blobs();
    std::vector<float> tag;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const int blob = static_cast<int>(std::lround(in.positions[i].x() / 0.3f));
        in.sensor_ids.push_back(static_cast<std::uint16_t>(blob));
        tag.push_back(static_cast<float>(i));
    }
    in.fields.push_back({"tag", tag});
    for (int b = 0; b < 3; ++b) {
        Sensor s;
        s.T_world_sensor.translation() = Eigen::Vector3d(b, 0.0, 2.0);
        in.sensors.push_back(s);
    }
    StageReport report;
    const Cloud out = SelectCluster(SelectCluster::Params{}).run(in, report);
    ASSERT_EQ(out.size(), 300u);
    ASSERT_EQ(out.normals.size(), 300u);
    ASSERT_EQ(out.sensor_ids.size(), 300u);
    ASSERT_EQ(out.sensors.size(), 3u);
    ASSERT_NE(out.field("tag"), nullptr);
    ASSERT_EQ(out.field("tag")->size(), 300u);
    for (std::size_t j = 0; j < out.size(); ++j) {
        const std::size_t i = static_cast<std::size_t>((*out.field("tag"))[j]);
        if (j > 0) {
            EXPECT_GT((*out.field("tag"))[j], (*out.field("tag"))[j - 1]);
        }
        EXPECT_EQ(out.positions[j], in.positions[i]);
        EXPECT_EQ(out.normals[j], in.normals[i]);
        EXPECT_EQ(out.sensor_of(j).origin(), Eigen::Vector3d(1.0, 0.0, 2.0));
    }
}

TEST(SelectCluster, ContractIsASelection) {
    const StageContract c = SelectCluster(SelectCluster::Params{}).contract();
    EXPECT_TRUE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, 0u);
}

TEST(SelectCluster, KeepsTheNearest) {
    SelectCluster::Params p;
    p.pick = ClusterPick::kNearest;
    p.point = {-0.1, 0.05, 0.0};
    StageReport report;
    const Cloud out = SelectCluster(p).run(three_blobs(), report);
    ASSERT_EQ(out.size(), 200u);
    for (const Eigen::Vector3f& q : out.positions) EXPECT_NEAR(q.x(), 0.0, 0.011);
    // C is nearest to this point but smaller than min_size, so B wins.
    p.point = {0.7, 0.0, 0.0};
    EXPECT_EQ(SelectCluster(p).run(three_blobs(), report).size(), 300u);
    p.min_size = 5;
    EXPECT_EQ(SelectCluster(p).run(three_blobs(), report).size(), 5u);
}

TEST(SelectCluster, LargestMatchesPcl) {
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<float> u(0.0f, 0.3f);
    Cloud in;
    for (int i = 0; i < 3000; ++i) in.positions.emplace_back(u(rng), u(rng), 0.5f * u(rng));
    SelectCluster::Params p;
    p.tolerance = 0.012;
    p.min_size = 1;
    StageReport report;
    const Cloud out = SelectCluster(p).run(in, report);

    const auto xyz = to_pcl_xyz(in.positions);
    auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> oracle;
    oracle.setClusterTolerance(0.012);
    oracle.setMinClusterSize(1);
    oracle.setSearchMethod(tree);
    oracle.setInputCloud(xyz);
    std::vector<pcl::PointIndices> clusters;
    oracle.extract(clusters);
    ASSERT_GE(clusters.size(), 3u);  // several components, so the choice matters
    ASSERT_GT(clusters[0].indices.size(), clusters[1].indices.size());
    EXPECT_EQ(report.counters[0].second, static_cast<double>(clusters.size()));
    ASSERT_EQ(out.size(), clusters[0].indices.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ(out.positions[i], in.positions[clusters[0].indices[i]]);
    }
}

TEST(SelectCluster, ChainsLinkAcrossGridCells) {
    // 200 points on a diagonal line: steps of 0.9 tolerance chain into one cluster across
    // many grid cells; steps of 1.1 tolerance leave 200 singletons.
    const Eigen::Vector3f direction = Eigen::Vector3f(1, 2, -2).normalized();
    for (const float step : {0.9f, 1.1f}) {
        Cloud in;
        for (int i = 0; i < 200; ++i) {
            in.positions.push_back(Eigen::Vector3f(0.3f, -0.1f, 0.7f) +
                                   step * 0.02f * static_cast<float>(i) * direction);
        }
        SelectCluster::Params p;
        p.min_size = 1;
        StageReport report;
        const Cloud out = SelectCluster(p).run(in, report);
        EXPECT_EQ(out.size(), step < 1.0f ? 200u : 1u) << "step " << step;
        EXPECT_EQ(report.counters[0].second, step < 1.0f ? 1.0 : 200.0) << "step " << step;
        // Ties between equal clusters go to the lowest input index.
        EXPECT_EQ(out.positions[0], in.positions[0]);
    }
}

TEST(SelectCluster, ClustersMatchPclOnAManyCellScene) {
    // Ten random blobs of varied density in a 1 m box, tolerance 0.01: every component (sizes and
    // members) equals PCL's.
    std::mt19937_64 rng(31);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Cloud in;
    for (int b = 0; b < 10; ++b) {
        const Eigen::Vector3d centre(u(rng), u(rng), u(rng));
        const double spread = 0.01 + 0.03 * u(rng);
        for (int i = 0; i < 800; ++i) {
            const Eigen::Vector3d q = centre + spread * Eigen::Vector3d(g(rng), g(rng), g(rng));
            in.positions.push_back(q.cast<float>());
        }
    }
    const auto xyz = to_pcl_xyz(in.positions);
    auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> oracle;
    oracle.setClusterTolerance(0.01);
    oracle.setMinClusterSize(1);
    oracle.setSearchMethod(tree);
    oracle.setInputCloud(xyz);
    std::vector<pcl::PointIndices> clusters;
    oracle.extract(clusters);
    ASSERT_GE(clusters.size(), 20u);
    SelectCluster::Params p;
    p.tolerance = 0.01;
    p.min_size = 1;
    StageReport report;
    const Cloud out = SelectCluster(p).run(in, report);
    EXPECT_EQ(report.counters[0].second, static_cast<double>(clusters.size()));
    ASSERT_EQ(out.size(), clusters[0].indices.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ(out.positions[i], in.positions[clusters[0].indices[i]]);
    }
    // Every PCL cluster, picked as the nearest to one of its points, comes back whole.
    p.pick = ClusterPick::kNearest;
    for (std::size_t c = 0; c < clusters.size(); c += 7) {
        const Eigen::Vector3d q = in.positions[clusters[c].indices.front()].cast<double>();
        p.point = {q.x(), q.y(), q.z()};
        const Cloud picked = SelectCluster(p).run(in, report);
        ASSERT_EQ(picked.size(), clusters[c].indices.size()) << "cluster " << c;
        for (std::size_t i = 0; i < picked.size(); ++i) {
            EXPECT_EQ(picked.positions[i], in.positions[clusters[c].indices[i]]);
        }
    }
}

TEST(SelectCluster, NoLargeEnoughClusterIsAnError) {
    SelectCluster::Params p;
    p.min_size = 301;
    StageReport report;
    expect_input_error([&] { SelectCluster(p).run(three_blobs(), report); },
                       "select_cluster: removed every point (505 in): no cluster has min_size = "
                       "301 points at tolerance = 0.02 m; raise tolerance or lower min_size");
}

TEST(SelectCluster, RefusesAnOverflowingGrid) {
    Cloud in;
    // Positions are float now: the largest finite float stands in for the former 1e300.
    in.positions = {{0.0f, std::numeric_limits<float>::max(), 0.0f}};
    StageReport report;
    expect_input_error([&] { SelectCluster(SelectCluster::Params{}).run(in, report); },
                       "select_cluster: tolerance = 0.02 is too small for point [0, "
                       "3.4028234663852886e+38, 0]; the grid index exceeds 2^62");
}

TEST(SelectCluster, ValidateRejectsEachRule) {
    SelectCluster::Params p;
    p.tolerance = -1.0;
    expect_input_error([&] { SelectCluster{p}; },
                       "select_cluster: tolerance = -1 must be finite and > 0");
    p = SelectCluster::Params{};
    p.pick = static_cast<ClusterPick>(7);
    expect_input_error([&] { SelectCluster{p}; },
                       "select_cluster: pick = 7 must be largest or nearest");
    p = SelectCluster::Params{};
    p.point[1] = std::numeric_limits<double>::infinity();
    expect_input_error([&] { SelectCluster{p}; },
                       "select_cluster: point = [0, inf, 0] must be finite");
    p = SelectCluster::Params{};
    p.min_size = 0;
    expect_input_error([&] { SelectCluster{p}; }, "select_cluster: min_size = 0 must be >= 1");
}

TEST(SelectCluster, PickNames) {
    EXPECT_EQ(cluster_pick_from_name("largest"), ClusterPick::kLargest);
    EXPECT_EQ(cluster_pick_from_name("nearest"), ClusterPick::kNearest);
    EXPECT_STREQ(cluster_pick_name(ClusterPick::kNearest), "nearest");
    expect_input_error([] { cluster_pick_from_name("biggest"); },
                       "select_cluster: pick = 'biggest' must be largest or nearest");
}

}  // namespace
}  // namespace fcgrasp
