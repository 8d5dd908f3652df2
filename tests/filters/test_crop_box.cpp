#include <gtest/gtest.h>
#include <pcl/filters/crop_box.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/crop_box.hpp"
#include "filters/stages_common.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

// The grid {-1, -0.75, ..., 1}^3: 729 points, exact in binary, with normals, a sensor per
// x column (sensor i + 4 at (i, 0, 2)) and a named field holding each point's grid code.
Cloud grid_box() {
    Cloud c;
    std::vector<float> tag;
    for (int i = -4; i <= 4; ++i) {
        for (int j = -4; j <= 4; ++j) {
            for (int k = -4; k <= 4; ++k) {
                c.positions.emplace_back(0.25f * i, 0.25f * j, 0.25f * k);
                c.normals.push_back(Eigen::Vector3f(i, j, k + 0.5f).normalized());
                c.sensor_ids.push_back(static_cast<std::uint16_t>(i + 4));
                tag.push_back(static_cast<float>(100 * i + 10 * j + k));
            }
        }
        Sensor s;
        s.T_world_sensor.translation() = Eigen::Vector3d(i, 0.0, 2.0);
        c.sensors.push_back(s);
    }
    c.fields.push_back({"tag", tag});
    return c;
}

TEST(CropBox, KeepsTheClosedBoxWithItsFields) {
    const Cloud in = grid_box();
    CropBox::Params p;
    p.min = {-0.5, -0.5, -0.5};
    p.max = {0.5, 0.5, 0.5};
    StageReport report;
    const Cloud out = CropBox(p).run(in, report);
    ASSERT_EQ(out.size(), 125u);  // 5 grid values per axis, bounds included
    ASSERT_EQ(out.normals.size(), 125u);
    ASSERT_EQ(out.sensor_ids.size(), 125u);
    ASSERT_EQ(out.sensors.size(), 9u);
    ASSERT_NE(out.field("tag"), nullptr);
    ASSERT_EQ(out.field("tag")->size(), 125u);
    for (std::size_t i = 0; i < out.size(); ++i) {
        EXPECT_LE(out.positions[i].cwiseAbs().maxCoeff(), 0.5f);
        const Eigen::Vector3f g = out.positions[i] / 0.25f;
        EXPECT_NEAR(out.normals[i].dot(Eigen::Vector3f(g.x(), g.y(), g.z() + 0.5f).normalized()),
                    1.0f, 1e-6f);
        EXPECT_EQ(out.sensor_of(i).origin(), Eigen::Vector3d(g.x(), 0.0, 2.0));
        EXPECT_EQ((*out.field("tag"))[i], 100 * g.x() + 10 * g.y() + g.z());
    }
    ASSERT_EQ(report.counters.size(), 1u);
    EXPECT_EQ(report.counters[0].first, "outside_dropped");
    EXPECT_EQ(report.counters[0].second, 729.0 - 125.0);
}

TEST(CropBox, ContractIsASelection) {
    const StageContract c = CropBox(CropBox::Params{}).contract();
    EXPECT_TRUE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
}

TEST(CropBox, MatchesPclCropBox) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    Cloud in;
    for (int i = 0; i < 5000; ++i) in.positions.emplace_back(u(rng), u(rng), u(rng));
    CropBox::Params p;
    p.min = {-0.3, -0.6, 0.1};
    p.max = {0.4, 0.2, 0.9};
    StageReport report;
    const Cloud out = CropBox(p).run(in, report);

    pcl::CropBox<pcl::PointXYZ> oracle;
    oracle.setInputCloud(to_pcl_xyz(in.positions));
    oracle.setMin(Eigen::Vector4f(-0.3f, -0.6f, 0.1f, 1.0f));
    oracle.setMax(Eigen::Vector4f(0.4f, 0.2f, 0.9f, 1.0f));
    pcl::Indices kept;
    oracle.filter(kept);
    // The bounds are compared in double here and in float by PCL: a point within float rounding
    // of a bound may differ; none does for this seed.
    ASSERT_EQ(out.size(), kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
        EXPECT_EQ(out.positions[i], in.positions[kept[i]]);
    }
}

TEST(CropBox, RemovingEveryPointIsAnError) {
    CropBox::Params p;
    p.min = {2, 2, 2};
    p.max = {3, 3, 3};
    StageReport report;
    expect_input_error([&] { CropBox(p).run(grid_box(), report); },
                       "crop_box: removed every point (729 in): no point lies inside the box min "
                       "[2, 2, 2] max [3, 3, 3]; check min/max (world frame, metres)");
}

TEST(CropBox, ValidateRejectsEachRule) {
    CropBox::Params p;
    p.min = {0.5, 0, 0};
    p.max = {0.5, 1, 1};
    expect_input_error([&] { CropBox{p}; }, "crop_box: min x = 0.5 must be < max x = 0.5");
    p = CropBox::Params{};
    p.min[2] = 2.0;
    expect_input_error([&] { CropBox{p}; }, "crop_box: min z = 2 must be < max z = 1");
    p = CropBox::Params{};
    p.max[1] = std::numeric_limits<double>::quiet_NaN();
    expect_input_error([&] { CropBox{p}; }, "crop_box: min/max y = -1/nan must be finite");
}

TEST(CropBox, RejectsEmptyAndInconsistentInput) {
    StageReport report;
    expect_input_error([&] { CropBox(CropBox::Params{}).run(Cloud{}, report); },
                       "crop_box: input cloud has no points; expected at least one");
    Cloud in = grid_box();
    in.normals.pop_back();
    expect_input_error([&] { CropBox(CropBox::Params{}).run(in, report); },
                       "crop_box: input has 728 normals for 729 points; expected none or one per "
                       "point");
}

}  // namespace
}  // namespace fcgrasp
