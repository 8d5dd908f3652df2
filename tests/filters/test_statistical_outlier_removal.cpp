#include <gtest/gtest.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/stages_common.hpp"
#include "filters/statistical_outlier_removal.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// 3000 points on the unit sphere with 1 mm noise plus 30 outliers 0.2 .. 0.5 m off the surface
// (drawn in double, stored as float).
Cloud noisy_sphere_with_outliers() {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.2, 0.5);
    Cloud c;
    for (int i = 0; i < 3000; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        c.positions.push_back((d * (1.0 + 0.001 * g(rng))).cast<float>());
        c.normals.push_back(d.cast<float>());
    }
    for (int i = 0; i < 30; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        c.positions.push_back((d * (1.0 + u(rng))).cast<float>());
        c.normals.push_back(d.cast<float>());
    }
    return c;
}

TEST(StatisticalOutlierRemoval, DropsTheFarOutliersAndKeepsTheirFields) {
    const Cloud in = noisy_sphere_with_outliers();
    StageReport report;
    const Cloud out =
        StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).run(in, report);
    ASSERT_EQ(out.normals.size(), out.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_LT(std::abs(out.positions[i].norm() - 1.0f), 0.1f);
        EXPECT_NEAR(out.normals[i].dot(out.positions[i].normalized()), 1.0f, 1e-2f);
    }
    EXPECT_LT(out.size(), 3000u);
    EXPECT_GT(out.size(), 2000u);
}

TEST(StatisticalOutlierRemoval, SelectionCarriesEveryPerPointArray) {
    // Each point with a sensor id i % 3 (sensor s at (0, 0, 3 + s)) and a "tag" field holding its
    // input index: the kept points keep them all, in input order.
    Cloud in = noisy_sphere_with_outliers();
    std::vector<float> tag;
    for (std::size_t i = 0; i < in.size(); ++i) {
        in.sensor_ids.push_back(static_cast<std::uint16_t>(i % 3));
        tag.push_back(static_cast<float>(i));
    }
    in.fields.push_back({"tag", tag});
    for (int s = 0; s < 3; ++s) {
        Sensor sensor;
        sensor.T_world_sensor.translation() = Eigen::Vector3d(0.0, 0.0, 3.0 + s);
        in.sensors.push_back(sensor);
    }
    StageReport report;
    const Cloud out =
        StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).run(in, report);
    ASSERT_LT(out.size(), in.size());
    ASSERT_EQ(out.normals.size(), out.size());
    ASSERT_EQ(out.sensor_ids.size(), out.size());
    ASSERT_EQ(out.sensors.size(), 3u);
    ASSERT_NE(out.field("tag"), nullptr);
    ASSERT_EQ(out.field("tag")->size(), out.size());
    for (std::size_t j = 0; j < out.size(); ++j) {
        const std::size_t i = static_cast<std::size_t>((*out.field("tag"))[j]);
        if (j > 0) {
            EXPECT_GT((*out.field("tag"))[j], (*out.field("tag"))[j - 1]);
        }
        EXPECT_EQ(out.positions[j], in.positions[i]);
        EXPECT_EQ(out.normals[j], in.normals[i]);
        EXPECT_EQ(out.sensor_of(j).origin(), Eigen::Vector3d(0.0, 0.0, 3.0 + i % 3));
    }
}

TEST(StatisticalOutlierRemoval, ContractIsASelection) {
    const StageContract c =
        StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).contract();
    EXPECT_TRUE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, 0u);
}

TEST(StatisticalOutlierRemoval, SameKeptSetAsPcl) {
    const Cloud in = noisy_sphere_with_outliers();
    for (const auto& [k, std_mul] : {std::pair<int, double>{20, 1.0}, {8, 0.5}, {40, 2.0}}) {
        StatisticalOutlierRemoval::Params p;
        p.k = k;
        p.std_mul = std_mul;
        StageReport report;
        const Cloud out = StatisticalOutlierRemoval(p).run(in, report);

        pcl::StatisticalOutlierRemoval<pcl::PointXYZ> oracle;
        oracle.setInputCloud(to_pcl_xyz(in.positions));
        oracle.setMeanK(k);
        oracle.setStddevMulThresh(std_mul);
        pcl::Indices kept;
        oracle.filter(kept);
        ASSERT_EQ(out.size(), kept.size()) << "k " << k << " std_mul " << std_mul;
        for (std::size_t i = 0; i < kept.size(); ++i) {
            EXPECT_EQ(out.positions[i], in.positions[kept[i]]);
        }
        ASSERT_EQ(report.counters.size(), 2u);
        EXPECT_EQ(report.counters[0].first, "outliers_dropped");
        EXPECT_EQ(report.counters[0].second, static_cast<double>(in.size() - kept.size()));
        EXPECT_EQ(report.counters[1].first, "distance_threshold");
    }
}

TEST(StatisticalOutlierRemoval, NeedsMoreThanKPoints) {
    Cloud in;
    for (int i = 0; i < 20; ++i) in.positions.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
    StageReport report;
    expect_input_error(
        [&] { StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).run(in, report); },
        "statistical_outlier_removal: k = 20 needs at least 21 points, the input has 20; "
        "lower k");
}

TEST(StatisticalOutlierRemoval, ValidateRejectsEachRule) {
    StatisticalOutlierRemoval::Params p;
    p.k = 0;
    expect_input_error([&] { StatisticalOutlierRemoval{p}; },
                       "statistical_outlier_removal: k = 0 must be >= 1");
    p = StatisticalOutlierRemoval::Params{};
    p.std_mul = -0.5;
    expect_input_error([&] { StatisticalOutlierRemoval{p}; },
                       "statistical_outlier_removal: std_mul = -0.5 must be finite and >= 0");
    p.std_mul = std::numeric_limits<double>::quiet_NaN();
    expect_input_error([&] { StatisticalOutlierRemoval{p}; },
                       "statistical_outlier_removal: std_mul = nan must be finite and >= 0");
}

}  // namespace
}  // namespace fcgrasp
