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
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// Points i·(1, 0, 0), so a position names its input index.
Cloud line(int n) {
    Cloud c;
    for (int i = 0; i < n; ++i) {
        c.positions.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
        c.normals.emplace_back(0.0f, 0.0f, 1.0f);
    }
    return c;
}

// line(n) with every per-point array: normals (1, i, 0) normalised, a sensor id i % 4 into a
// table of 4 sensors (sensor s at (s, 0, 5)) and a "tag" field holding each point's index.
Cloud tagged_line(int n) {
    Cloud c;
    std::vector<float> tag;
    for (int i = 0; i < n; ++i) {
        c.positions.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
        c.normals.push_back(Eigen::Vector3f(1.0f, static_cast<float>(i), 0.0f).normalized());
        c.sensor_ids.push_back(static_cast<std::uint16_t>(i % 4));
        tag.push_back(static_cast<float>(i));
    }
    for (int s = 0; s < 4; ++s) {
        Sensor sensor;
        sensor.T_world_sensor.translation() = Eigen::Vector3d(s, 0.0, 5.0);
        c.sensors.push_back(sensor);
    }
    c.fields.push_back({"tag", tag});
    return c;
}

// Every output point j is the input point tag[j] with all its per-point arrays.
void expect_carries_every_array(const Cloud& in, const Cloud& out) {
    ASSERT_EQ(out.normals.size(), out.size());
    ASSERT_EQ(out.sensor_ids.size(), out.size());
    ASSERT_EQ(out.sensors.size(), in.sensors.size());
    ASSERT_NE(out.field("tag"), nullptr);
    ASSERT_EQ(out.field("tag")->size(), out.size());
    for (std::size_t j = 0; j < out.size(); ++j) {
        const float tag = (*out.field("tag"))[j];
        const std::size_t i = static_cast<std::size_t>(tag);
        ASSERT_LT(i, in.size());
        EXPECT_EQ(out.positions[j], in.positions[i]);
        EXPECT_EQ(out.normals[j], in.normals[i]);
        EXPECT_EQ(out.sensor_ids[j], in.sensor_ids[i]);
        EXPECT_EQ(out.sensor_of(j).origin(), Eigen::Vector3d(i % 4, 0.0, 5.0));
    }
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

TEST(Sample, RandomSelectionCarriesEveryPerPointArray) {
    const Cloud in = tagged_line(500);
    Sample::Params p;
    p.count = 120;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 120u);
    expect_carries_every_array(in, out);
    // A selection: in input order.
    for (std::size_t j = 1; j < out.size(); ++j) {
        EXPECT_LT((*out.field("tag"))[j - 1], (*out.field("tag"))[j]);
    }
}

TEST(Sample, FarthestCarriesEveryPerPointArrayInSelectionOrder) {
    const Cloud in = tagged_line(101);
    Sample::Params p;
    p.count = 5;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 5u);
    expect_carries_every_array(in, out);
    // New data in selection order: the centre, the two ends, then the quarter points.
    EXPECT_EQ(*out.field("tag"), (std::vector<float>{50, 0, 100, 25, 75}));
}

TEST(Sample, ContractSelectsOnlyForRandom) {
    Sample::Params p;
    StageContract c = Sample(p).contract();
    EXPECT_TRUE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, 0u);
    p.method = SampleMethod::kFarthest;
    c = Sample(p).contract();
    EXPECT_FALSE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, 0u);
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
    for (const Eigen::Vector3f& q : out.positions) xs.push_back(q.x());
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
        for (const Eigen::Vector3f& q : Sample(p).run(line(10), report).positions) {
            ++hits[static_cast<int>(q.x())];
        }
    }
    for (const int h : hits) EXPECT_NEAR(h / 2000.0, 0.3, 0.05);
}

TEST(Sample, FarthestStartsNearestTheCentroid) {
    // x = 0..9 and 100: the centroid is x = 145 / 11 = 13.2, nearest to x = 9; then 100, then 0.
    Cloud in = line(10);
    in.positions.emplace_back(100.0f, 0.0f, 0.0f);
    in.normals.emplace_back(0.0f, 0.0f, 1.0f);
    Sample::Params p;
    p.count = 4;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out.normals.size(), 4u);
    EXPECT_EQ(out.positions[0].x(), 9.0f);
    EXPECT_EQ(out.positions[1].x(), 100.0f);
    EXPECT_EQ(out.positions[2].x(), 0.0f);
    EXPECT_EQ(out.positions[3].x(), 4.0f);  // 4 and 5 tie at distance 4 and 4; lowest index
}

TEST(Sample, FarthestBreaksTiesByLowestIndex) {
    // Cube corners i = (x, y, z) bits: all tie for the first pick, 7 is opposite to 0, and then
    // 1..6 all lie at distance 1 from {0, 7}.
    Cloud in;
    for (int i = 0; i < 8; ++i) {
        in.positions.emplace_back(static_cast<float>(i & 1), static_cast<float>((i >> 1) & 1),
                                  static_cast<float>((i >> 2) & 1));
    }
    Sample::Params p;
    p.count = 4;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(in, report);
    ASSERT_EQ(out.size(), 4u);
    EXPECT_EQ(out.positions[0], Eigen::Vector3f(0, 0, 0));
    EXPECT_EQ(out.positions[1], Eigen::Vector3f(1, 1, 1));
    EXPECT_EQ(out.positions[2], Eigen::Vector3f(1, 0, 0));
    EXPECT_EQ(out.positions[3], Eigen::Vector3f(0, 1, 0));
}

TEST(Sample, FarthestCoversALineEvenly) {
    Sample::Params p;
    p.count = 3;
    p.method = SampleMethod::kFarthest;
    StageReport report;
    const Cloud out = Sample(p).run(line(101), report);
    EXPECT_EQ(out.positions[0].x(), 50.0f);
    EXPECT_EQ(out.positions[1].x(), 0.0f);
    EXPECT_EQ(out.positions[2].x(), 100.0f);
}

TEST(Sample, CountAboveThePointsIsAnError) {
    Sample::Params p;
    p.count = 90;
    StageReport report;
    EXPECT_EQ(Sample(p).run(line(90), report).size(), 90u);
    p.count = 91;
    expect_input_error([&] { Sample(p).run(line(90), report); },
                       "sample: count = 91 but only 90 points are available; lower count");
    p.method = SampleMethod::kFarthest;
    expect_input_error([&] { Sample(p).run(line(90), report); },
                       "sample: count = 91 but only 90 points are available; lower count");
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
