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

Cloud random_box(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.05, 0.1);
    Cloud c;
    for (int i = 0; i < n; ++i) c.positions.emplace_back(u(rng), u(rng), u(rng));
    c.width = static_cast<std::uint32_t>(n);
    return c;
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
        EXPECT_LT((out.positions[i] - e).norm(), 1e-6) << "voxel " << i;
    }
}

TEST(VoxelDownsample, AveragesNormalsAndOrigins) {
    // Two voxels of edge 1: {p0, p1, p2} in [0,1)^3 and {p3} in [1,2) x [0,1)^2.
    Cloud in;
    in.positions = {{0.1, 0.1, 0.1}, {0.3, 0.5, 0.9}, {0.8, 0.3, 0.2}, {1.5, 0.5, 0.5}};
    in.normals = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(-1, 0, 0),
                  Eigen::Vector3d(0, 0, 1)};
    in.sensor_origins = {{0, 0, 3}, {0, 0, 6}, {3, 0, 0}, {1, 1, 1}};
    in.width = 4;
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    ASSERT_EQ(out.size(), 2u);
    EXPECT_LT((out.positions[0] - Eigen::Vector3d(0.4, 0.3, 0.4)).norm(), 1e-15);
    EXPECT_EQ(out.positions[1], Eigen::Vector3d(1.5, 0.5, 0.5));
    // Unoriented: -x is flipped to +x before averaging, so the sum is (2, -1, 0).
    EXPECT_LT((out.normals[0] - Eigen::Vector3d(2, -1, 0).normalized()).norm(), 1e-15);
    EXPECT_EQ(out.normals[1], Eigen::Vector3d(0, 0, 1));
    EXPECT_LT((out.sensor_origins[0] - Eigen::Vector3d(1, 0, 3)).norm(), 1e-15);
    EXPECT_EQ(out.sensor_origins[1], Eigen::Vector3d(1, 1, 1));
    EXPECT_EQ(out.dense_positions, in.positions);

    // Inward normals are summed as they are: (0, -1, 0) remains.
    in.normals_inward = true;
    const Cloud inward = VoxelDownsample(p).run(in, report);
    EXPECT_EQ(inward.normals[0], Eigen::Vector3d(0, -1, 0));
    EXPECT_TRUE(inward.normals_inward);
}

TEST(VoxelDownsample, AveragesAndRenormalisesSensorAxes) {
    Cloud in;
    in.positions = {
        {0.1, 0.1, 0.1}, {0.3, 0.5, 0.9}, {0.8, 0.3, 0.2}, {1.5, 0.5, 0.5}, {1.6, 0.6, 0.6}};
    in.sensor_origins.assign(5, Eigen::Vector3d::Zero());
    in.sensor_axes = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 0),
                      Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0)};
    in.width = 5;
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    ASSERT_EQ(out.sensor_axes.size(), 2u);
    EXPECT_LT((out.sensor_axes[0] - Eigen::Vector3d(0, 1, 2).normalized()).norm(), 1e-15);
    // Opposite axes cancel: the voxel keeps its first point's axis.
    EXPECT_EQ(out.sensor_axes[1], Eigen::Vector3d(1, 0, 0));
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
    for (const Eigen::Vector3d& q : in.positions) {
        cells.push_back({{static_cast<std::int64_t>(std::floor(q.z() / 0.013)),
                          static_cast<std::int64_t>(std::floor(q.y() / 0.013)),
                          static_cast<std::int64_t>(std::floor(q.x() / 0.013))},
                         q});
    }
    std::stable_sort(cells.begin(), cells.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<Eigen::Vector3d> expected;
    for (std::size_t b = 0; b < cells.size();) {
        std::size_t e = b;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (; e < cells.size() && cells[e].first == cells[b].first; ++e) sum += cells[e].second;
        expected.push_back(sum / static_cast<double>(e - b));
        b = e;
    }
    EXPECT_EQ(out.positions, expected);
}

TEST(VoxelDownsample, OpposingInwardNormalsDropTheVoxel) {
    Cloud in;
    in.positions = {{0.1, 0.1, 0.1}, {0.2, 0.2, 0.2}, {1.5, 0.5, 0.5}};
    in.normals = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 0, 1)};
    in.normals_inward = true;
    in.width = 3;
    VoxelDownsample::Params p;
    p.leaf_size = 1.0;
    StageReport report;
    const Cloud out = VoxelDownsample(p).run(in, report);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out.positions[0], Eigen::Vector3d(1.5, 0.5, 0.5));
    EXPECT_EQ(report.counters[1],
              (std::pair<std::string, double>("opposing_normal_voxels_dropped", 1.0)));

    in.positions.pop_back();
    in.normals.pop_back();
    in.width = 2;
    expect_input_error([&] { VoxelDownsample(p).run(in, report); },
                       "voxel_downsample: removed every point (2 in): every voxel had opposing "
                       "inward normals; lower leaf_size");
}

TEST(VoxelDownsample, KeepsExistingDensePositionsAndDropsHoles) {
    Cloud in = random_box(400, 3);
    in.width = 20;
    in.height = 20;
    in.positions[7].setConstant(std::numeric_limits<double>::quiet_NaN());
    StageReport report;
    const Cloud out = VoxelDownsample(VoxelDownsample::Params{}).run(in, report);
    EXPECT_FALSE(out.organised());
    EXPECT_EQ(out.width, out.size());
    EXPECT_EQ(out.dense_positions.size(), 399u);
    EXPECT_EQ(report.counters[0], (std::pair<std::string, double>("non_finite_dropped", 1.0)));

    in.dense_positions = {{1, 2, 3}};
    EXPECT_EQ(VoxelDownsample(VoxelDownsample::Params{}).run(in, report).dense_positions,
              in.dense_positions);
}

TEST(VoxelDownsample, RefusesAnOverflowingGrid) {
    Cloud in;
    in.positions = {{1e300, 0, 0}};
    in.width = 1;
    StageReport report;
    expect_input_error([&] { VoxelDownsample(VoxelDownsample::Params{}).run(in, report); },
                       "voxel_downsample: leaf_size = 0.004 is too small for point [1e+300, 0, "
                       "0]; the voxel index exceeds 2^62");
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
