#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "filters/sample.hpp"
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

// Points i·(1, 0, 0), so a position names its input index.
Cloud line(int n) {
    Cloud c;
    for (int i = 0; i < n; ++i) {
        c.positions.emplace_back(i, 0, 0);
        c.normals.emplace_back(0, 0, 1);
    }
    c.width = static_cast<std::uint32_t>(n);
    return c;
}

TEST(Sample, RandomGivesExactlyCountDistinctPointsInInputOrder) {
    Sample::Params p;
    p.count = 300;
    StageReport report;
    const Cloud out = Sample(p).run(line(1000), report);
    ASSERT_EQ(out.size(), 300u);
    EXPECT_EQ(out.normals.size(), 300u);
    for (std::size_t i = 1; i < out.size(); ++i) {
        EXPECT_LT(out.positions[i - 1].x(), out.positions[i].x());
    }
    const Cloud again = Sample(p).run(line(1000), report);
    EXPECT_EQ(out.positions, again.positions);
    p.seed = 2;
    EXPECT_NE(Sample(p).run(line(1000), report).positions, out.positions);
}

TEST(Sample, RandomIsPortable) {
    // Regenerate with the stage if the algorithm changes on purpose; it must not change with the
    // compiler or standard library (mt19937_64 is specified, uniform_below is ours).
    Sample::Params p;
    p.count = 5;
    p.seed = 1;
    StageReport report;
    const Cloud out = Sample(p).run(line(100), report);
    std::vector<double> xs;
    for (const Eigen::Vector3d& q : out.positions) xs.push_back(q.x());
    EXPECT_EQ(xs, (std::vector<double>{0, 28, 45, 62, 79}));
    std::mt19937_64 rng(1);
    EXPECT_EQ(uniform_below(rng, 10), 2469588189546311528ull % 10);
}

TEST(Sample, RandomIsUniform) {
    // Each of 10 points should be picked count/n = 30 % of 2000 draws; 5 sigma is about 0.05.
    Sample::Params p;
    p.count = 3;
    std::vector<int> hits(10, 0);
    StageReport report;
    for (std::uint64_t seed = 0; seed < 2000; ++seed) {
        p.seed = seed;
        for (const Eigen::Vector3d& q : Sample(p).run(line(10), report).positions) {
            ++hits[static_cast<int>(q.x())];
        }
    }
    for (const int h : hits) EXPECT_NEAR(h / 2000.0, 0.3, 0.05);
}

TEST(Sample, FarthestStartsNearestTheCentroid) {
    // x = 0..9 and 100: the centroid is x = 145 / 11 = 13.2, nearest to x = 9; then 100, then 0.
    Cloud in = line(10);
    in.positions.emplace_back(100, 0, 0);
    in.normals.emplace_back(0, 0, 1);
    in.width = 11;
    Sample::Params p;
    p.count = 4;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out.positions[0].x(), 9.0);
    EXPECT_EQ(out.positions[1].x(), 100.0);
    EXPECT_EQ(out.positions[2].x(), 0.0);
    EXPECT_EQ(out.positions[3].x(), 4.0);  // 4 and 5 tie at distance 4 and 4; lowest index
}

TEST(Sample, FarthestBreaksTiesByLowestIndex) {
    // Cube corners i = (x, y, z) bits: all tie for the first pick, 7 is opposite to 0, and then
    // 1..6 all lie at distance 1 from {0, 7}.
    Cloud in;
    for (int i = 0; i < 8; ++i) in.positions.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    in.width = 8;
    Sample::Params p;
    p.count = 4;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out.positions[0], Eigen::Vector3d(0, 0, 0));
    EXPECT_EQ(out.positions[1], Eigen::Vector3d(1, 1, 1));
    EXPECT_EQ(out.positions[2], Eigen::Vector3d(1, 0, 0));
    EXPECT_EQ(out.positions[3], Eigen::Vector3d(0, 1, 0));
}

TEST(Sample, FarthestCoversALineEvenly) {
    Sample::Params p;
    p.count = 3;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(line(101), report);
    EXPECT_EQ(out.positions[0].x(), 50.0);
    EXPECT_EQ(out.positions[1].x(), 0.0);
    EXPECT_EQ(out.positions[2].x(), 100.0);
}

TEST(Sample, OrganisedInputDropsHoles) {
    Cloud in = line(100);
    in.width = 10;
    in.height = 10;
    for (int i = 0; i < 100; i += 10) in.positions[i].setConstant(std::nan(""));
    Sample::Params p;
    p.count = 90;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    EXPECT_EQ(out.size(), 90u);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("non_finite_dropped", 10.0)));
    p.count = 91;
    expect_input_error([&] { Sample(p).run(in, report); },
                       "sample: count = 91 but only 90 finite points are available; lower count");
}

TEST(Sample, ValidateRejectsEachRule) {
    Sample::Params p;
    p.count = 0;
    expect_input_error([&] { Sample{p}; }, "sample: count = 0 must be >= 1");
    p = Sample::Params{};
    p.method = static_cast<SampleMethod>(3);
    expect_input_error([&] { Sample{p}; }, "sample: method = 3 must be random or farthest");
    EXPECT_EQ(sample_method_from_name("farthest"), SampleMethod::kFarthest);
    EXPECT_STREQ(sample_method_name(SampleMethod::kRandom), "random");
    expect_input_error([] { sample_method_from_name("uniform"); },
                       "sample: method = 'uniform' must be random or farthest");
}

}  // namespace
}  // namespace fcgrasp
