#include <gtest/gtest.h>
#include <pcl/filters/radius_outlier_removal.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/radius_outlier_removal.hpp"
#include "filters/stages_common.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// A 1 cm grid of 30 x 30 points on z = 0 plus 10 isolated points 0.5 m above it.
Cloud grid_with_isolated_points() {
    Cloud c;
    for (int i = 0; i < 30; ++i) {
        for (int j = 0; j < 30; ++j) c.positions.emplace_back(0.01f * i, 0.01f * j, 0.0f);
    }
    for (int i = 0; i < 10; ++i) c.positions.emplace_back(0.1f * i, 0.0f, 0.5f);
    // Two sensors, alternating, so that the selection must carry the ids.
    c.sensors.resize(2);
    for (std::size_t i = 0; i < c.size(); ++i) c.sensor_ids.push_back(i % 2);
    return c;
}

TEST(RadiusOutlierRemoval, CountsGridNeighboursExactly) {
    // Radius 1.5 cm reaches the 8 grid neighbours: corners have 3, edges 5, inner points 8.
    RadiusOutlierRemoval::Params p;
    p.radius = 0.015;
    p.min_neighbors = 5;
    StageReport report;
    const Cloud out = RadiusOutlierRemoval(p).run(grid_with_isolated_points(), report);
    EXPECT_EQ(out.size(), 900u - 4u);
    ASSERT_EQ(out.sensor_ids.size(), out.size());
    // The grid's corners are points 0, 29, 870 and 899: point 1 (sensor 1) is now first.
    EXPECT_EQ(out.sensor_ids[0], 1);
    EXPECT_EQ(out.positions[0], Eigen::Vector3f(0.0f, 0.01f, 0.0f));
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("outliers_dropped", 14.0)));
    EXPECT_TRUE(RadiusOutlierRemoval(p).contract().selects);
    p.min_neighbors = 6;
    const Cloud inner = RadiusOutlierRemoval(p).run(grid_with_isolated_points(), report);
    EXPECT_EQ(inner.size(), 28u * 28u);
}

TEST(RadiusOutlierRemoval, SameKeptSetAsPcl) {
    std::mt19937_64 rng(11);
    std::normal_distribution<float> g(0.0f, 0.05f);
    Cloud in;
    for (int i = 0; i < 4000; ++i) in.positions.emplace_back(g(rng), g(rng), g(rng));
    for (const auto& [radius, min_neighbors] :
         {std::pair<double, int>{0.01, 2}, {0.02, 10}, {0.03, 30}}) {
        RadiusOutlierRemoval::Params p;
        p.radius = radius;
        p.min_neighbors = min_neighbors;
        StageReport report;
        const Cloud out = RadiusOutlierRemoval(p).run(in, report);

        pcl::RadiusOutlierRemoval<pcl::PointXYZ> oracle;
        oracle.setInputCloud(to_pcl_xyz(in.positions));
        oracle.setRadiusSearch(radius);
        oracle.setMinNeighborsInRadius(min_neighbors);
        pcl::Indices kept;
        oracle.filter(kept);
        ASSERT_EQ(out.size(), kept.size()) << "radius " << radius;
        for (std::size_t i = 0; i < kept.size(); ++i) {
            EXPECT_EQ(out.positions[i], in.positions[kept[i]]);
        }
    }
}

TEST(RadiusOutlierRemoval, RemovingEveryPointIsAnError) {
    RadiusOutlierRemoval::Params p;
    p.radius = 0.005;
    p.min_neighbors = 1;
    StageReport report;
    expect_input_error([&] { RadiusOutlierRemoval(p).run(grid_with_isolated_points(), report); },
                       "radius_outlier_removal: removed every point (910 in): no point has "
                       "min_neighbors = 1 neighbours within radius = 0.005 m; raise radius or "
                       "lower min_neighbors");
}

TEST(RadiusOutlierRemoval, ValidateRejectsEachRule) {
    RadiusOutlierRemoval::Params p;
    p.radius = 0.0;
    expect_input_error([&] { RadiusOutlierRemoval{p}; },
                       "radius_outlier_removal: radius = 0 must be finite and > 0");
    p = RadiusOutlierRemoval::Params{};
    p.min_neighbors = 0;
    expect_input_error([&] { RadiusOutlierRemoval{p}; },
                       "radius_outlier_removal: min_neighbors = 0 must be >= 1");
}

}  // namespace
}  // namespace fcgrasp
