#include <gtest/gtest.h>
#include <pcl/filters/statistical_outlier_removal.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/stages_common.hpp"
#include "filters/statistical_outlier_removal.hpp"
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

// 3000 points on the unit sphere with 1 mm noise plus 30 outliers 0.2 .. 0.5 m off the surface.
Cloud noisy_sphere_with_outliers() {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(0.2, 0.5);
    Cloud c;
    for (int i = 0; i < 3000; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        c.positions.push_back(d * (1.0 + 0.001 * g(rng)));
        c.normals.push_back(d);
    }
    for (int i = 0; i < 30; ++i) {
        const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        c.positions.push_back(d * (1.0 + u(rng)));
        c.normals.push_back(d);
    }
    c.width = static_cast<std::uint32_t>(c.size());
    return c;
}

TEST(StatisticalOutlierRemoval, DropsTheFarOutliersAndKeepsTheirFields) {
    const Cloud in = noisy_sphere_with_outliers();
    StageReport report;
    const Cloud out =
        StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).run(in, report);
    ASSERT_EQ(out.normals.size(), out.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_LT(std::abs(out.positions[i].norm() - 1.0), 0.1);
        EXPECT_NEAR(out.normals[i].dot(out.positions[i].normalized()), 1.0, 1e-2);
    }
    EXPECT_LT(out.size(), 3000u);
    EXPECT_GT(out.size(), 2000u);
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
        EXPECT_EQ(report.counters[1].first, "outliers_dropped");
        EXPECT_EQ(report.counters[1].second, static_cast<double>(in.size() - kept.size()));
    }
}

TEST(StatisticalOutlierRemoval, OrganisedInputDropsHolesFirst) {
    Cloud in = noisy_sphere_with_outliers();
    in.width = 101;
    in.height = 30;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i = 0; i < in.size(); i += 7) in.positions[i].setConstant(nan);
    StageReport report;
    const StatisticalOutlierRemoval stage(StatisticalOutlierRemoval::Params{});
    const Cloud out = stage.run(in, report);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(report.counters[0].first, "non_finite_dropped");
    EXPECT_EQ(report.counters[0].second, 433.0);

    StageReport finite_report;
    const Cloud expected = stage.run(finite_copy(in, finite_report), finite_report);
    EXPECT_EQ(out.positions, expected.positions);
}

TEST(StatisticalOutlierRemoval, NeedsMoreThanKPoints) {
    Cloud in;
    for (int i = 0; i < 20; ++i) in.positions.emplace_back(i, 0.0, 0.0);
    in.width = 20;
    StageReport report;
    expect_input_error(
        [&] { StatisticalOutlierRemoval(StatisticalOutlierRemoval::Params{}).run(in, report); },
        "statistical_outlier_removal: k = 20 needs at least 21 finite points, the input has 20; "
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
