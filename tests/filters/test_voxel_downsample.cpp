#include <gtest/gtest.h>
#include <pcl/filters/voxel_grid.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "filters/stages_common.hpp"
#include "filters/voxel_downsample.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

Cloud random_box(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(-0.05f, 0.1f);
    Cloud c;
    for (int i = 0; i < n; ++i) c.positions.emplace_back(u(rng), u(rng), u(rng));
    return c;
}

Sensor sensor_at(const Eigen::Vector3d& origin) {
    Sensor s;
    s.T_world_sensor.translation() = origin;
    return s;
}

TEST(VoxelDownsample, SameCentroidsAsPclVoxelGrid) {
    const Cloud in = random_box(20000, 21);
    VoxelDownsample::Params p;
    p.leaf_size = 0.01;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);

    pcl::VoxelGrid<pcl::PointXYZ> oracle;
    oracle.setInputCloud(to_pcl_xyz(in.positions));
    oracle.setLeafSize(0.01f, 0.01f, 0.01f);
    pcl::PointCloud<pcl::PointXYZ> expected;
    oracle.filter(expected);
    ASSERT_EQ(out.size(), expected.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const Eigen::Vector3d e(expected[i].x, expected[i].y, expected[i].z);
        EXPECT_LT((out.positions[i].cast<double>() - e).norm(), 1e-6) << "voxel " << i;
    }
}

TEST(VoxelDownsample, ContractMakesNewPointsAndAddsTheDensePoints) {
    const StageContract c = VoxelDownsample(VoxelDownsample::Params{}).contract();
    EXPECT_FALSE(c.selects);
    EXPECT_EQ(c.needs, 0u);
    EXPECT_EQ(c.makes, 0u);
    EXPECT_EQ(c.removes, 0u);
    EXPECT_EQ(c.reads, 0u);
    EXPECT_EQ(c.adds, static_cast<std::uint32_t>(kContextDensePoints));
}

TEST(VoxelDownsample, AveragesNormalsAndFieldsAndKeepsTheFirstSensor) {
    // Two voxels of edge 1: {p0, p1, p2} in [0,1)^3 and {p3} in [1,2) x [0,1)^2.
    Cloud in;
    in.positions = {{0.1f, 0.1f, 0.1f}, {0.3f, 0.5f, 0.9f}, {0.8f, 0.3f, 0.2f}, {1.5f, 0.5f, 0.5f}};
    in.normals = {Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, -1, 0), Eigen::Vector3f(-1, 0, 0),
                  Eigen::Vector3f(0, 0, 1)};
    in.sensors = {sensor_at({0, 0, 3}), sensor_at({0, 0, 6}), sensor_at({3, 0, 0}),
                  sensor_at({1, 1, 1})};
    in.sensor_ids = {1, 0, 2, 3};
    in.fields.push_back({"tag", {0.0f, 1.0f, 5.0f, 3.0f}});
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    PipelineContext context;
    const Cloud out = VoxelDownsample(p).run(in, context, report);
    ASSERT_EQ(out.size(), 2u);
    // The centroids are summed in double and stored as float: within float rounding (1e-15 in
    // double before).
    EXPECT_LT((out.positions[0].cast<double>() - Eigen::Vector3d(0.4, 0.3, 0.4)).norm(), 1e-7);
    EXPECT_EQ(out.positions[1], Eigen::Vector3f(1.5f, 0.5f, 0.5f));
    // Unoriented: -x is flipped to +x before averaging, so the sum is (2, -1, 0); float normals.
    ASSERT_EQ(out.normals.size(), 2u);
    EXPECT_LT((out.normals[0].cast<double>() - Eigen::Vector3d(2, -1, 0).normalized()).norm(),
              1e-7);
    EXPECT_EQ(out.normals[1], Eigen::Vector3f(0, 0, 1));
    // A voxel's sensor is that of its first point (the sensor table carries over).
    ASSERT_EQ(out.sensors.size(), 4u);
    EXPECT_EQ(out.sensor_ids, (std::vector<std::uint16_t>{1, 3}));
    EXPECT_EQ(out.sensor_of(0).origin(), Eigen::Vector3d(0, 0, 6));
    EXPECT_EQ(out.sensor_of(1).origin(), Eigen::Vector3d(1, 1, 1));
    // Named fields are averaged.
    ASSERT_NE(out.field("tag"), nullptr);
    EXPECT_EQ(*out.field("tag"), (std::vector<float>{2.0f, 3.0f}));
    EXPECT_EQ(context.dense_positions, in.positions);

    // Inward normals are summed as they are: (0, -1, 0) remains.
    in.normals_inward = true;
    const Cloud inward = VoxelDownsample(p).run(in, report);
    EXPECT_EQ(inward.normals[0], Eigen::Vector3f(0, -1, 0));
    EXPECT_TRUE(inward.normals_inward);
}

TEST(VoxelDownsample, KeepsTheFirstPointsSensorAndItsAxis) {
    // Replaces the averaging of per-point sensor axes: a voxel takes the sensor (with its pose
    // and optical axis) of its first point; with one sensor there are no ids to carry.
    Cloud in;
    in.positions = {{0.1f, 0.1f, 0.1f},
                    {0.3f, 0.5f, 0.9f},
                    {0.8f, 0.3f, 0.2f},
                    {1.5f, 0.5f, 0.5f},
                    {1.6f, 0.6f, 0.6f}};
    Sensor looking_x, looking_minus_x;
    looking_x.has_axis = true;
    looking_x.T_world_sensor.linear() =
        Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    looking_minus_x = looking_x;
    looking_minus_x.T_world_sensor.linear() =
        Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Sensor looking_z;
    looking_z.has_axis = true;
    in.sensors = {looking_z, looking_x, looking_minus_x};
    in.sensor_ids = {0, 1, 1, 2, 1};
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    ASSERT_EQ(out.size(), 2u);
    EXPECT_TRUE(out.has_sensor_axes());
    EXPECT_EQ(out.sensor_ids, (std::vector<std::uint16_t>{0, 2}));
    EXPECT_LT((out.sensor_of(0).axis() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
    // Opposite axes in one voxel do not cancel: it keeps its first point's, -x.
    EXPECT_LT((out.sensor_of(1).axis() - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-15);

    in.sensors = {looking_x};
    in.sensor_ids.clear();
    const Cloud single = VoxelDownsample(p).run(in, report);
    EXPECT_TRUE(single.sensor_ids.empty());
    ASSERT_EQ(single.sensors.size(), 1u);
    EXPECT_LT((single.sensor_of(1).axis() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
}

TEST(VoxelDownsample, OutputOrderAndCentroidsMatchASortedReference) {
    // Negative and positive cells, many points per voxel: the hash grid gives the same voxels,
    // in (z, y, x) order, as sorting the points by cell.
    const Cloud in = random_box(30000, 8);
    VoxelDownsample::Params p;
    p.leaf_size = 0.013;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    std::vector<std::pair<std::array<std::int64_t, 3>, Eigen::Vector3d>> cells;
    for (const Eigen::Vector3f& f : in.positions) {
        const Eigen::Vector3d q = f.cast<double>();
        cells.push_back({{static_cast<std::int64_t>(std::floor(q.z() / 0.013)),
                          static_cast<std::int64_t>(std::floor(q.y() / 0.013)),
                          static_cast<std::int64_t>(std::floor(q.x() / 0.013))},
                         q});
    }
    std::stable_sort(cells.begin(), cells.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    // Summed in double in input order and stored as float, as the stage does: exactly equal.
    std::vector<Eigen::Vector3f> expected;
    for (std::size_t b = 0; b < cells.size();) {
        std::size_t e = b;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (; e < cells.size() && cells[e].first == cells[b].first; ++e) sum += cells[e].second;
        expected.push_back((sum / static_cast<double>(e - b)).cast<float>());
        b = e;
    }
    EXPECT_EQ(out.positions, expected);
}

TEST(VoxelDownsample, OpposingInwardNormalsDropTheVoxel) {
    Cloud in;
    in.positions = {{0.1f, 0.1f, 0.1f}, {0.2f, 0.2f, 0.2f}, {1.5f, 0.5f, 0.5f}};
    in.normals = {Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(-1, 0, 0), Eigen::Vector3f(0, 0, 1)};
    in.normals_inward = true;
    in.fields.push_back({"tag", {0.0f, 1.0f, 2.0f}});
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out.positions[0], Eigen::Vector3f(1.5f, 0.5f, 0.5f));
    ASSERT_EQ(out.normals.size(), 1u);
    ASSERT_NE(out.field("tag"), nullptr);
    EXPECT_EQ(*out.field("tag"), std::vector<float>{2.0f});
    ASSERT_EQ(report.counters.size(), 1u);
    EXPECT_EQ(report.counters[0],
              (std::pair<std::string, double>("opposing_normal_voxels_dropped", 1.0)));

    in.positions.pop_back();
    in.normals.pop_back();
    in.fields[0].values.pop_back();
    expect_input_error([&] { VoxelDownsample(p).run(in, report); },
                       "voxel_downsample: removed every point (2 in): every voxel had opposing "
                       "inward normals; lower leaf_size");
}

TEST(VoxelDownsample, SetsTheDensePositionsOnlyWhenAbsent) {
    const Cloud in = random_box(400, 3);
    StageReport report;
    PipelineContext context;
    const Cloud out = VoxelDownsample(VoxelDownsample::Params{}).run(in, context, report);
    EXPECT_LT(out.size(), in.size());
    EXPECT_EQ(context.dense_positions, in.positions);

    // A second voxel_downsample (or dense points set earlier) leaves them as they were.
    PipelineContext earlier;
    earlier.dense_positions = {{1.0f, 2.0f, 3.0f}};
    VoxelDownsample(VoxelDownsample::Params{}).run(in, earlier, report);
    EXPECT_EQ(earlier.dense_positions, (std::vector<Eigen::Vector3f>{{1.0f, 2.0f, 3.0f}}));
    VoxelDownsample(VoxelDownsample::Params{}).run(out, context, report);
    EXPECT_EQ(context.dense_positions, in.positions);
}

TEST(VoxelDownsample, RefusesAnOverflowingGrid) {
    Cloud in;
    // Positions are float now: the largest finite float stands in for the former 1e300.
    in.positions = {{std::numeric_limits<float>::max(), 0.0f, 0.0f}};
    StageReport report;
    expect_input_error([&] { VoxelDownsample(VoxelDownsample::Params{}).run(in, report); },
                       "voxel_downsample: leaf_size = 0.004 is too small for point "
                       "[3.4028234663852886e+38, 0, 0]; the voxel index exceeds 2^62");
}

TEST(VoxelDownsample, ValidateRejectsEachRule) {
    VoxelDownsample::Params p;
    p.leaf_size = 0.0;
    expect_input_error([&] { VoxelDownsample{p}; }, "voxel_downsample: leaf_size = 0 must be > 0");
    p.leaf_size = std::numeric_limits<double>::quiet_NaN();
    expect_input_error([&] { VoxelDownsample{p}; },
                       "voxel_downsample: leaf_size = nan must be > 0");
}

}  // namespace
}  // namespace fcgrasp
