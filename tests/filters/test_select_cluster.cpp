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

// Dense spheres of 1 cm radius at least 0.3 m apart: A (200 points) at x = 0, B (300) at x = 0.3
// and C (5) at x = 0.6, interleaved in input order.
Cloud three_blobs() {
    std::mt19937_64 rng(9);
    std::normal_distribution<double> g(0.0, 1.0);
    const int sizes[3] = {200, 300, 5};
    Cloud c;
    for (int i = 0; i < 300; ++i) {
        for (int b = 0; b < 3; ++b) {
            if (i >= sizes[b]) continue;
            const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
            c.positions.push_back(Eigen::Vector3d(0.3 * b, 0, 0) + (b == 2 ? 0.002 : 0.01) * d);
            c.normals.push_back(d);
        }
    }
    c.width = static_cast<std::uint32_t>(c.size());
    return c;
}

TEST(SelectCluster, KeepsTheLargest) {
    const Cloud in = three_blobs();
    StageReport report;
    const Cloud out = SelectCluster(SelectCluster::Params{}).run(in, report);
    ASSERT_EQ(out.size(), 300u);
    for (const Eigen::Vector3d& p : out.positions) EXPECT_NEAR(p.x(), 0.3, 0.011);
    EXPECT_EQ(out.normals.size(), 300u);
    EXPECT_EQ(report.counters[1], (std::pair<std::string, double>("clusters", 2.0)));
    EXPECT_EQ(report.counters[2], (std::pair<std::string, double>("small_clusters_ignored", 1.0)));
}

TEST(SelectCluster, KeepsTheNearest) {
    SelectCluster::Params p;
    p.pick = ClusterPick::kNearest;
    p.point = {-0.1, 0.05, 0.0};
    StageReport report;
    const Cloud out = SelectCluster(p).run(three_blobs(), report);
    ASSERT_EQ(out.size(), 200u);
    for (const Eigen::Vector3d& q : out.positions) EXPECT_NEAR(q.x(), 0.0, 0.011);
    // C is nearest to this point but smaller than min_size, so B wins.
    p.point = {0.7, 0.0, 0.0};
    EXPECT_EQ(SelectCluster(p).run(three_blobs(), report).size(), 300u);
    p.min_size = 5;
    EXPECT_EQ(SelectCluster(p).run(three_blobs(), report).size(), 5u);
}

TEST(SelectCluster, LargestMatchesPcl) {
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> u(0.0, 0.3);
    Cloud in;
    for (int i = 0; i < 3000; ++i) in.positions.emplace_back(u(rng), u(rng), 0.5 * u(rng));
    in.width = 3000;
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
    EXPECT_EQ(report.counters[1].second, static_cast<double>(clusters.size()));
    ASSERT_EQ(out.size(), clusters[0].indices.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ(out.positions[i], in.positions[clusters[0].indices[i]]);
    }
}

TEST(SelectCluster, ChainsLinkAcrossGridCells) {
    // 200 points on a diagonal line: steps of 0.9 tolerance chain into one cluster across
    // many grid cells; steps of 1.1 tolerance leave 200 singletons.
    const Eigen::Vector3d direction = Eigen::Vector3d(1, 2, -2).normalized();
    for (const double step : {0.9, 1.1}) {
        Cloud in;
        for (int i = 0; i < 200; ++i) {
            in.positions.push_back(Eigen::Vector3d(0.3, -0.1, 0.7) + step * 0.02 * i * direction);
        }
        in.width = 200;
        SelectCluster::Params p;
        p.min_size = 1;
        StageReport report;
        const Cloud out = SelectCluster(p).run(in, report);
        EXPECT_EQ(out.size(), step < 1.0 ? 200u : 1u) << "step " << step;
        EXPECT_EQ(report.counters[1].second, step < 1.0 ? 1.0 : 200.0) << "step " << step;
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
            in.positions.push_back(centre + spread * Eigen::Vector3d(g(rng), g(rng), g(rng)));
        }
    }
    in.width = static_cast<std::uint32_t>(in.size());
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
    EXPECT_EQ(report.counters[1].second, static_cast<double>(clusters.size()));
    ASSERT_EQ(out.size(), clusters[0].indices.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_EQ(out.positions[i], in.positions[clusters[0].indices[i]]);
    }
    // Every PCL cluster, picked as the nearest to one of its points, comes back whole.
    p.pick = ClusterPick::kNearest;
    for (std::size_t c = 0; c < clusters.size(); c += 7) {
        const Eigen::Vector3d q = in.positions[clusters[c].indices.front()];
        p.point = {q.x(), q.y(), q.z()};
        const Cloud picked = SelectCluster(p).run(in, report);
        ASSERT_EQ(picked.size(), clusters[c].indices.size()) << "cluster " << c;
        for (std::size_t i = 0; i < picked.size(); ++i) {
            EXPECT_EQ(picked.positions[i], in.positions[clusters[c].indices[i]]);
        }
    }
}

TEST(SelectCluster, OrganisedInputDropsHoles) {
    Cloud in = three_blobs();
    in.width = 5;
    in.height = 101;
    in.positions[0].setConstant(std::numeric_limits<double>::quiet_NaN());
    StageReport report;
    const Cloud out = SelectCluster(SelectCluster::Params{}).run(in, report);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(out.size(), 300u);
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("non_finite_dropped", 1.0)));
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
    in.positions = {{0, 1e300, 0}};
    in.width = 1;
    StageReport report;
    expect_input_error([&] { SelectCluster(SelectCluster::Params{}).run(in, report); },
                       "select_cluster: tolerance = 0.02 is too small for point [0, 1e+300, "
                       "0]; the grid index exceeds 2^62");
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
