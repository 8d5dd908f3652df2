#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/sources/pose.hpp"
#include "pipeline/sources/scan.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const std::string kBunnyDir = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/bunny_scans";
const float kNaNf = std::numeric_limits<float>::quiet_NaN();

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ = fs::temp_directory_path() / ("fcgrasp_test_scan_" + std::to_string(::getpid()) +
                                            "_" + std::to_string(counter++));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string write(const std::string& name, const std::string& content) const {
        std::ofstream(path(name), std::ios::binary) << content;
        return path(name);
    }

  private:
    fs::path dir_;
};

template <typename Body>
std::string error_of(Body&& body) {
    try {
        body();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

enum class PcdFormat { kAscii, kBinary, kBinaryCompressed };

template <typename PointT>
void save_pcd(const std::string& path, const pcl::PointCloud<PointT>& cloud, PcdFormat format) {
    int result = -1;
    if (format == PcdFormat::kAscii) {
        result = pcl::io::savePCDFileASCII(path, cloud);
    } else if (format == PcdFormat::kBinary) {
        result = pcl::io::savePCDFileBinary(path, cloud);
    } else {
        result = pcl::io::savePCDFileBinaryCompressed(path, cloud);
    }
    ASSERT_EQ(result, 0) << path;
}

// Values exactly representable in float32 (and short in ascii), so every format is exact.
pcl::PointCloud<pcl::PointNormal> small_cloud_with_normals() {
    pcl::PointCloud<pcl::PointNormal> cloud;
    for (int i = 0; i < 6; ++i) {
        pcl::PointNormal p;
        p.x = 0.25f * i, p.y = -0.5f * i, p.z = 1.0f + 0.125f * i;
        p.normal_x = 0.0f, p.normal_y = 0.0f, p.normal_z = 2.0f;  // normalised on load
        p.curvature = 0.0f;
        cloud.push_back(p);
    }
    return cloud;
}

// ---------------------------------------------------------------------------------------------
// The Stanford bunny: ten real scans registered by bun.conf.

double fraction_near_reference(const Cloud& fused, const pcl::KdTreeFLANN<pcl::PointXYZ>& tree,
                               double radius_m) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::size_t> pick(0, fused.size() - 1);
    constexpr int kSamples = 2000;
    int near = 0;
    std::vector<int> index(1);
    std::vector<float> squared(1);
    for (int s = 0; s < kSamples; ++s) {
        const Eigen::Vector3f& p = fused.positions[pick(rng)];
        pcl::PointXYZ query(p.x(), p.y(), p.z());
        if (tree.nearestKSearch(query, 1, index, squared) == 1 &&
            std::sqrt(squared[0]) < radius_m) {
            ++near;
        }
    }
    return static_cast<double>(near) / kSamples;
}

TEST(Bunny, TenScansFusedWithBunConfPosesMatchTheReconstruction) {
    const std::vector<NamedPose> poses = read_bunny_conf(kBunnyDir + "/bun.conf");
    ASSERT_EQ(poses.size(), 10u);
    std::vector<Cloud> conjugated, unconjugated;
    std::size_t total = 0;
    for (const NamedPose& pose : poses) {
        // The scans are stored as binary_compressed PCD (see tests/data/SOURCE.md).
        const std::string path = fs::path(pose.path).replace_extension(".pcd").string();
        ScanParams params;
        params.T_world_scan = pose.T_world_scan;
        Scan scan = load_scan(path, params);
        EXPECT_EQ(scan.dropped_non_finite, 0u);
        // Unorganised: one row of WIDTH points, none of them a hole.
        EXPECT_EQ(scan.height, 1u);
        EXPECT_EQ(scan.width, scan.cloud.size());
        EXPECT_EQ(scan.holes, 0u);
        // The pose gives the scan's one sensor (every point's), at the scan frame's origin.
        ASSERT_EQ(scan.cloud.sensors.size(), 1u);
        EXPECT_TRUE(scan.cloud.sensor_ids.empty());
        EXPECT_EQ(scan.cloud.sensors[0].origin(), pose.T_world_scan.translation());
        EXPECT_FALSE(scan.cloud.sensors[0].has_axis);
        total += scan.cloud.size();
        conjugated.push_back(std::move(scan.cloud));
        // The same quaternion used as stored (world = R·p + t) instead of conjugated.
        params.T_world_scan->linear() = pose.T_world_scan.linear().transpose();
        unconjugated.push_back(load_scan(path, params).cloud);
    }
    EXPECT_EQ(total, 362272u);
    const Cloud fused = fuse_scans(conjugated);
    ASSERT_EQ(fused.size(), total);
    // Fusion appends one sensor per scan and gives every point its scan's sensor.
    ASSERT_EQ(fused.sensors.size(), poses.size());
    ASSERT_EQ(fused.sensor_ids.size(), total);
    for (std::size_t s = 0; s < poses.size(); ++s) {
        EXPECT_EQ(fused.sensors[s].origin(), poses[s].T_world_scan.translation()) << s;
    }
    EXPECT_EQ(fused.sensor_ids.front(), 0u);
    EXPECT_EQ(fused.sensor_ids.back(), poses.size() - 1);
    EXPECT_EQ(fused.sensor_of(total - 1).origin(), poses.back().T_world_scan.translation());

    const TriangleMesh reference = load_mesh(kBunnyDir + "/bun_zipper_res2.ply");
    ASSERT_EQ(reference.vertices.size(), 8171u);
    pcl::PointCloud<pcl::PointXYZ>::Ptr vertices(new pcl::PointCloud<pcl::PointXYZ>);
    for (const Eigen::Vector3d& v : reference.vertices) {
        vertices->push_back(pcl::PointXYZ(static_cast<float>(v.x()), static_cast<float>(v.y()),
                                          static_cast<float>(v.z())));
    }
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(vertices);

    const double good = fraction_near_reference(fused, tree, 0.002);
    const double bad = fraction_near_reference(fuse_scans(unconjugated), tree, 0.002);
    EXPECT_GE(good, 0.95);
    EXPECT_LT(bad, 0.5);
    std::cout << "within 2 mm of the reconstruction: conjugated " << good << ", as stored " << bad
              << "\n";
}

// ---------------------------------------------------------------------------------------------
// PCD

class PcdFormats : public ::testing::TestWithParam<PcdFormat> {};

TEST_P(PcdFormats, LoadsPointsWithNormals) {
    TempDir dir;
    const pcl::PointCloud<pcl::PointNormal> written = small_cloud_with_normals();
    const std::string path = dir.path("normals.pcd");
    save_pcd(path, written, GetParam());
    const Scan scan = load_scan(path);
    ASSERT_EQ(scan.cloud.size(), written.size());
    ASSERT_TRUE(scan.cloud.has_normals());
    EXPECT_FALSE(scan.cloud.normals_inward);
    EXPECT_EQ(scan.height, 1u);
    EXPECT_EQ(scan.width, written.size());
    EXPECT_FALSE(scan.had_viewpoint);
    EXPECT_FALSE(scan.cloud.has_sensors());
    for (std::size_t i = 0; i < written.size(); ++i) {
        EXPECT_EQ(scan.cloud.positions[i],
                  Eigen::Vector3f(written[i].x, written[i].y, written[i].z));
        EXPECT_EQ(scan.cloud.normals[i], Eigen::Vector3f(0, 0, 1));
    }
}

TEST_P(PcdFormats, LoadsPointsWithoutNormals) {
    TempDir dir;
    pcl::PointCloud<pcl::PointXYZ> written;
    for (int i = 0; i < 5; ++i) written.push_back(pcl::PointXYZ(0.5f * i, 1.0f, -0.25f * i));
    const std::string path = dir.path("xyz.pcd");
    save_pcd(path, written, GetParam());
    const Scan scan = load_scan(path);
    ASSERT_EQ(scan.cloud.size(), 5u);
    EXPECT_FALSE(scan.cloud.has_normals());
    EXPECT_EQ(scan.cloud.positions[4], Eigen::Vector3f(2.0f, 1.0f, -1.0f));
}

TEST_P(PcdFormats, OrganisedCloudDropsAndCountsItsHoles) {
    TempDir dir;
    pcl::PointCloud<pcl::PointXYZ> written(4, 3);
    for (std::size_t i = 0; i < written.size(); ++i) {
        written[i] = pcl::PointXYZ(0.25f * i, 0.5f, 1.0f);
    }
    written[1].x = kNaNf;
    written[6].z = std::numeric_limits<float>::infinity();
    written[11] = pcl::PointXYZ(kNaNf, kNaNf, kNaNf);
    written.is_dense = false;
    const std::string path = dir.path("organised.pcd");
    save_pcd(path, written, GetParam());
    const Scan scan = load_scan(path);
    // The file's organisation is reported; the cloud holds only the 9 valid points.
    EXPECT_EQ(scan.width, 4u);
    EXPECT_EQ(scan.height, 3u);
    EXPECT_EQ(scan.holes, 3u);
    EXPECT_EQ(scan.dropped_non_finite, 0u);
    ASSERT_EQ(scan.cloud.size(), 12u - 3u);
    // The valid points in file (row-major) order: the holes 1, 6 and 11 are absent.
    std::size_t j = 0;
    for (std::size_t i = 0; i < 12; ++i) {
        const bool hole = i == 1 || i == 6 || i == 11;
        if (hole) continue;
        ASSERT_LT(j, scan.cloud.size());
        EXPECT_TRUE(scan.cloud.positions[j].allFinite()) << i;
        EXPECT_EQ(scan.cloud.positions[j], Eigen::Vector3f(0.25f * i, 0.5f, 1.0f)) << i;
        ++j;
    }
    EXPECT_EQ(j, scan.cloud.size());
}

TEST_P(PcdFormats, UnorganisedNonFinitePointsAreDroppedAndCounted) {
    TempDir dir;
    pcl::PointCloud<pcl::PointNormal> written = small_cloud_with_normals();
    written[2].y = kNaNf;
    written[4].normal_z = kNaNf;  // a point without a valid normal is dropped too
    written.is_dense = false;
    const std::string path = dir.path("holes.pcd");
    save_pcd(path, written, GetParam());
    const Scan scan = load_scan(path);
    EXPECT_EQ(scan.dropped_non_finite, 2u);
    EXPECT_EQ(scan.holes, 0u);
    ASSERT_EQ(scan.cloud.size(), 4u);
    // Scan::width/height are the file's (6 x 1); the cloud has the 4 valid points.
    EXPECT_EQ(scan.width, 6u);
    EXPECT_EQ(scan.height, 1u);
    EXPECT_EQ(scan.cloud.normals.size(), 4u);
    EXPECT_EQ(scan.cloud.positions[2], Eigen::Vector3f(0.75f, -1.5f, 1.375f));
}

INSTANTIATE_TEST_SUITE_P(AllDataKinds, PcdFormats,
                         ::testing::Values(PcdFormat::kAscii, PcdFormat::kBinary,
                                           PcdFormat::kBinaryCompressed));

TEST(LoadScan, ScaleConvertsUnitsBeforeThePose) {
    TempDir dir;
    const std::string path = dir.path("millimetres.pcd");
    save_pcd(path, small_cloud_with_normals(), PcdFormat::kBinary);
    ScanParams params;
    params.scale = 0.001;
    const Scan mm = load_scan(path, params);
    // Positions are float32 now: tolerances are float-sized (about 1e-7 relative to the
    // coordinates, ~2e-10 m here and ~4e-7 m for the posed points near (1, 2, 3) m), where
    // double allowed 1e-18 and 1e-15.
    EXPECT_LT(
        (mm.cloud.positions[4].cast<double>() - Eigen::Vector3d(0.001, -0.002, 0.0015)).norm(),
        1e-9);

    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
    params.T_world_scan = T;
    const Scan posed = load_scan(path, params);
    EXPECT_LT((posed.cloud.positions[4].cast<double>() - T * Eigen::Vector3d(0.001, -0.002, 0.0015))
                  .norm(),
              1e-6);
    EXPECT_LT((posed.cloud.normals[4].cast<double>() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-6);
    // The pose is the scan's one sensor (position only, no optical axis).
    ASSERT_EQ(posed.cloud.sensors.size(), 1u);
    EXPECT_TRUE(posed.cloud.sensor_ids.empty());
    EXPECT_EQ(posed.cloud.sensors[0].origin(), T.translation());
    EXPECT_FALSE(posed.cloud.sensors[0].has_axis);
    EXPECT_FALSE(posed.cloud.has_sensor_axes());
    // Without a pose or VIEWPOINT, no sensor.
    EXPECT_FALSE(mm.cloud.has_sensors());
}

TEST(LoadScan, NonDefaultViewpointGivesTheSensorOrigin) {
    TempDir dir;
    pcl::PointCloud<pcl::PointXYZ> written;
    written.push_back(pcl::PointXYZ(1.0f, 0.0f, 0.0f));
    written.push_back(pcl::PointXYZ(0.0f, 1.0f, 0.0f));
    written.sensor_origin_ = Eigen::Vector4f(10.0f, 20.0f, 30.0f, 0.0f);
    const std::string path = dir.path("viewpoint.pcd");
    save_pcd(path, written, PcdFormat::kAscii);
    ScanParams params;
    params.scale = 0.5;
    const Scan scan = load_scan(path, params);
    EXPECT_TRUE(scan.had_viewpoint);
    ASSERT_EQ(scan.cloud.size(), 2u);
    // One sensor, every point's, at the scaled VIEWPOINT.
    ASSERT_EQ(scan.cloud.sensors.size(), 1u);
    EXPECT_TRUE(scan.cloud.sensor_ids.empty());
    EXPECT_EQ(scan.cloud.sensors[0].origin(), Eigen::Vector3d(5.0, 10.0, 15.0));
    EXPECT_EQ(scan.cloud.sensor_of(1).origin(), Eigen::Vector3d(5.0, 10.0, 15.0));
    EXPECT_FALSE(scan.cloud.sensors[0].has_axis);

    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(1.0, 1.0, 1.0);
    params.T_world_scan = T;
    const Cloud posed = load_scan(path, params).cloud;
    ASSERT_EQ(posed.sensors.size(), 1u);
    EXPECT_EQ(posed.sensors[0].origin(), Eigen::Vector3d(6.0, 11.0, 16.0));
}

TEST(LoadScan, ReadsDoubleFieldsAndIgnoresOthers) {
    TempDir dir;
    const std::string path = dir.write("double.pcd",
                                       "VERSION 0.7\nFIELDS intensity x y z label\n"
                                       "SIZE 4 8 8 8 4\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n"
                                       "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n"
                                       "DATA ascii\n0.5 0.1 0.2 0.3 7\n0.5 -1e-3 nan 2 8\n");
    const Scan scan = load_scan(path);
    ASSERT_EQ(scan.cloud.size(), 1u);
    // Float64 fields are read as double, then stored as the nearest float32.
    EXPECT_EQ(scan.cloud.positions[0], Eigen::Vector3d(0.1, 0.2, 0.3).cast<float>());
    EXPECT_EQ(scan.dropped_non_finite, 1u);
}

TEST(LoadScan, RejectsBadPcdFiles) {
    TempDir dir;
    const std::string header =
        "VERSION 0.7\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
        "POINTS 1\nDATA ascii\n";
    const std::string no_z = dir.write("no_z.pcd", "FIELDS x y\n" + header + "1 2\n");
    EXPECT_EQ(error_of([&] { load_scan(no_z); }),
              no_z + ": missing field(s) z; the file has x y but x y z are needed");

    const std::string partial =
        dir.write("partial.pcd",
                  "FIELDS x y z normal_x\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 1\n"
                  "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 4\n");
    EXPECT_EQ(error_of([&] { load_scan(partial); }),
              partial +
                  ": has normal field(s) normal_x but not normal_y normal_z; normals need "
                  "all three or none");

    const std::string integer =
        dir.write("integer.pcd",
                  "FIELDS x y z\nSIZE 4 4 2\nTYPE F F I\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                  "POINTS 1\nDATA ascii\n1 2 3\n");
    EXPECT_EQ(error_of([&] { load_scan(integer); }),
              integer +
                  ": field z is TYPE I SIZE 2 COUNT 1; coordinates and normals must be "
                  "TYPE F SIZE 4 or 8 COUNT 1");

    const std::string word =
        dir.write("word.pcd",
                  "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                  "POINTS 1\nDATA ascii\n1 two 3\n");
    EXPECT_EQ(error_of([&] { load_scan(word); }),
              word + ": line 9: point 0: 'two' is not a number");

    pcl::PointCloud<pcl::PointXYZ> written;
    for (int i = 0; i < 100; ++i) written.push_back(pcl::PointXYZ(1.0f * i, 0.0f, 0.0f));
    const std::string full = dir.path("full.pcd");
    save_pcd(full, written, PcdFormat::kBinary);
    std::string bytes;
    {
        std::ifstream in(full, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const std::string truncated = dir.write("truncated.pcd", bytes.substr(0, bytes.size() - 100));
    EXPECT_EQ(error_of([&] { load_scan(truncated); }),
              truncated +
                  ": truncated: the header declares 100 points of 12 bytes (1200 bytes "
                  "of binary data) but only 1100 bytes follow the header");
}

TEST(LoadScan, RejectsAZeroLengthNormal) {
    TempDir dir;
    pcl::PointCloud<pcl::PointNormal> written = small_cloud_with_normals();
    written[3].normal_z = 0.0f;
    const std::string path = dir.path("zero_normal.pcd");
    save_pcd(path, written, PcdFormat::kBinary);
    EXPECT_EQ(error_of([&] { load_scan(path); }),
              path +
                  ": point 3 has a zero-length normal; normals must have length >= 1e-6 (or "
                  "be NaN when unknown)");
}

TEST(LoadScan, RejectsMissingFilesUnknownExtensionsAndBadParams) {
    EXPECT_EQ(error_of([] { load_scan("/nonexistent/scan.pcd"); }),
              "/nonexistent/scan.pcd: file not found; expected a scan (.pcd or .ply point set)");
    TempDir dir;
    const std::string xyz = dir.write("scan.xyz", "1 2 3\n");
    EXPECT_EQ(error_of([&] { load_scan(xyz); }),
              xyz + ": unknown scan extension '.xyz'; expected .pcd or .ply");
    ScanParams params;
    params.scale = 0.0;
    EXPECT_EQ(error_of([&] { load_scan(xyz, params); }),
              "scale: = 0 must be finite and > 0 (file units to metres, e.g. 0.001 for "
              "millimetres)");
}

// ---------------------------------------------------------------------------------------------
// PLY point sets

TEST(LoadScan, ReadsAsciiPlyWithNormalsAndSkipsTheRangeGrid) {
    TempDir dir;
    // Shaped like the Cyberware scans: obj_info lines and a range_grid element after the vertices.
    const std::string path = dir.write("scan.ply",
                                       "ply\nformat ascii 1.0\nobj_info num_cols 2\n"
                                       "element vertex 3\nproperty float x\nproperty float y\n"
                                       "property float z\nproperty float nx\nproperty float ny\n"
                                       "property float nz\nelement range_grid 4\n"
                                       "property list uchar int vertex_indices\nend_header\n"
                                       "-0.06325 0.0359793 0.0420873 0 0 3\n"
                                       "1 2 3 0 -2 0\n"
                                       "nan 0 0 1 0 0\n"
                                       "1 0\n0\n1 1\n0\n");
    const Scan scan = load_scan(path);
    EXPECT_EQ(scan.dropped_non_finite, 1u);
    ASSERT_EQ(scan.cloud.size(), 2u);
    // Declared float: the values are the float32 nearest to the text, as a binary file holds.
    EXPECT_EQ(scan.cloud.positions[0], Eigen::Vector3f(-0.06325f, 0.0359793f, 0.0420873f));
    EXPECT_EQ(scan.cloud.normals[1], Eigen::Vector3f(0, -1, 0));
    EXPECT_FALSE(scan.had_viewpoint);
}

TEST(LoadScan, ReadsBinaryPly) {
    TempDir dir;
    std::string bytes =
        "ply\nformat binary_little_endian 1.0\ncomment test\nelement vertex 2\n"
        "property uchar flags\nproperty double x\nproperty double y\nproperty float z\n"
        "end_header\n";
    const auto append = [&](const auto& value) {
        bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
    };
    append(std::uint8_t{1}), append(0.1), append(0.2), append(0.25f);
    append(std::uint8_t{2}), append(-1.0), append(-2.0), append(-3.0f);
    const std::string path = dir.write("binary.ply", bytes);
    const Scan scan = load_scan(path);
    ASSERT_EQ(scan.cloud.size(), 2u);
    // Double properties are stored as the nearest float32.
    EXPECT_EQ(scan.cloud.positions[0], Eigen::Vector3d(0.1, 0.2, 0.25).cast<float>());
    EXPECT_EQ(scan.cloud.positions[1], Eigen::Vector3f(-1.0f, -2.0f, -3.0f));
    EXPECT_FALSE(scan.cloud.has_normals());

    const std::string truncated = dir.write("truncated.ply", bytes.substr(0, bytes.size() - 4));
    EXPECT_EQ(error_of([&] { load_scan(truncated); }),
              truncated + ": truncated: the binary data ends in vertex 1");
}

TEST(LoadScan, RefusesAPlyMesh) {
    TempDir dir;
    const std::string path = dir.write("mesh.ply",
                                       "ply\nformat ascii 1.0\nelement vertex 3\n"
                                       "property float x\nproperty float y\nproperty float z\n"
                                       "element face 1\nproperty list uchar int vertex_indices\n"
                                       "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    EXPECT_EQ(error_of([&] { load_scan(path); }),
              path +
                  ": has 1 face entries; this is a mesh, expected a point set (load meshes "
                  "with the mesh source)");
}

// ---------------------------------------------------------------------------------------------
// Fusion

// Holes no longer reach a cloud (the source drops them), so the organised scan here is loaded
// from a PCD with a hole: its fused points are the valid ones.
TEST(FuseScans, DropsOrganisationHolesAndFieldsNotEveryScanHas) {
    TempDir dir;
    pcl::PointCloud<pcl::PointNormal> grid(2, 2);
    const float xyz[4][3] = {{0, 0, 1}, {kNaNf, kNaNf, kNaNf}, {1, 0, 1}, {1, 1, 1}};
    for (std::size_t i = 0; i < 4; ++i) {
        grid[i].x = xyz[i][0], grid[i].y = xyz[i][1], grid[i].z = xyz[i][2];
        grid[i].normal_x = 0.0f, grid[i].normal_y = 0.0f, grid[i].normal_z = -1.0f;
        grid[i].curvature = 0.0f;
    }
    grid.is_dense = false;
    const std::string path = dir.path("organised.pcd");
    save_pcd(path, grid, PcdFormat::kBinary);
    ScanParams at_origin;
    at_origin.T_world_scan = Eigen::Isometry3d::Identity();
    const Scan scan = load_scan(path, at_origin);
    EXPECT_EQ(scan.holes, 1u);
    const Cloud& organised = scan.cloud;
    ASSERT_EQ(organised.size(), 3u);
    ASSERT_TRUE(organised.has_normals());
    ASSERT_EQ(organised.sensors.size(), 1u);

    Cloud plain;
    plain.positions = {{5, 5, 5}};
    Sensor far;
    far.T_world_sensor.translation() = Eigen::Vector3d(9, 9, 9);
    plain.sensors = {far};

    const Cloud fused = fuse_scans({organised, plain});
    ASSERT_EQ(fused.size(), 4u);
    for (const Eigen::Vector3f& p : fused.positions) EXPECT_TRUE(p.allFinite());
    EXPECT_FALSE(fused.has_normals());
    // One sensor per input; each point's id says which.
    ASSERT_TRUE(fused.has_sensors());
    ASSERT_EQ(fused.sensors.size(), 2u);
    EXPECT_EQ(fused.sensors[0].origin(), Eigen::Vector3d::Zero());
    EXPECT_EQ(fused.sensors[1].origin(), Eigen::Vector3d(9, 9, 9));
    EXPECT_EQ(fused.sensor_ids, (std::vector<std::uint16_t>{0, 0, 0, 1}));
    EXPECT_EQ(fused.positions[1], Eigen::Vector3f(1, 0, 1));
    EXPECT_EQ(fused.positions[3], Eigen::Vector3f(5, 5, 5));
    EXPECT_EQ(fused.sensor_of(3).origin(), Eigen::Vector3d(9, 9, 9));
    EXPECT_EQ(fused.sensor_of(2).origin(), Eigen::Vector3d::Zero());

    const Cloud with_normals = fuse_scans({organised, organised});
    EXPECT_EQ(with_normals.size(), 6u);
    EXPECT_EQ(with_normals.normals.size(), 6u);
    EXPECT_EQ(with_normals.sensors.size(), 2u);
    // Sensors, too, are kept only when every scan has them.
    Cloud unknown;
    unknown.positions = {{7, 7, 7}};
    const Cloud partly = fuse_scans({organised, unknown});
    EXPECT_EQ(partly.size(), 4u);
    EXPECT_FALSE(partly.has_sensors());
    EXPECT_TRUE(partly.sensor_ids.empty());
    EXPECT_EQ(fuse_scans({}).size(), 0u);
}

// ---------------------------------------------------------------------------------------------
// fit_organised_camera

// A 64 x 48 camera frame of known intrinsics (fx 60, fy 55, cx 31.7, cy 23.2) at VIEWPOINT
// (0.1, -0.05, 0.2): pixel (u, v) sees the tilted, rippled surface at depth z(u, v) along its
// ray, (u - cx) / fx · z, (v - cy) / fy · z, z in the sensor frame; every 7th pixel is a hole.
pcl::PointCloud<pcl::PointXYZ> pinhole_frame(const Eigen::Vector3f& origin) {
    pcl::PointCloud<pcl::PointXYZ> frame(64, 48);
    for (int v = 0; v < 48; ++v) {
        for (int u = 0; u < 64; ++u) {
            const int i = v * 64 + u;
            if (i % 7 == 3) {
                frame[i] = pcl::PointXYZ(kNaNf, kNaNf, kNaNf);
                continue;
            }
            const double z = 0.8 + 0.004 * u + 0.002 * v + 0.03 * std::sin(0.3 * u + 0.2 * v);
            frame[i] = pcl::PointXYZ(static_cast<float>((u - 31.7) / 60.0 * z + origin.x()),
                                     static_cast<float>((v - 23.2) / 55.0 * z + origin.y()),
                                     static_cast<float>(z + origin.z()));
        }
    }
    frame.is_dense = false;
    frame.sensor_origin_ = Eigen::Vector4f(origin.x(), origin.y(), origin.z(), 0.0f);
    return frame;
}

TEST(FitOrganisedCamera, RecoversThePinholeOfACameraFrame) {
    TempDir dir;
    const Eigen::Vector3f origin(0.1f, -0.05f, 0.2f);
    const std::string path = dir.path("frame.pcd");
    save_pcd(path, pinhole_frame(origin), PcdFormat::kBinary);
    Scan scan = load_scan(path);
    ASSERT_EQ(scan.width, 64u);
    ASSERT_EQ(scan.height, 48u);
    ASSERT_EQ(scan.holes, 439u);  // i % 7 == 3 for i < 3072
    ASSERT_EQ(scan.cloud.sensors.size(), 1u);
    DepthImage image;
    ASSERT_TRUE(fit_organised_camera(scan, &image));
    const Sensor& sensor = scan.cloud.sensors.front();
    ASSERT_TRUE(sensor.intrinsics.has_value());
    EXPECT_NEAR(sensor.intrinsics->fx, 60.0, 1e-3);
    EXPECT_NEAR(sensor.intrinsics->fy, 55.0, 1e-3);
    EXPECT_NEAR(sensor.intrinsics->cx, 31.7, 1e-3);
    EXPECT_NEAR(sensor.intrinsics->cy, 23.2, 1e-3);
    EXPECT_TRUE(sensor.has_axis);
    EXPECT_EQ(sensor.image_width, 64u);
    EXPECT_EQ(sensor.image_height, 48u);
    // The depth image holds each point's z in the sensor frame at its pixel, 0 at the holes.
    ASSERT_EQ(image.width, 64u);
    ASSERT_EQ(image.height, 48u);
    ASSERT_EQ(image.z_m.size(), 64u * 48u);
    std::size_t j = 0;
    for (std::size_t i = 0; i < image.z_m.size(); ++i) {
        if (i % 7 == 3) {
            EXPECT_EQ(image.z_m[i], 0.0f) << i;
            continue;
        }
        ASSERT_LT(j, scan.cloud.size());
        ASSERT_EQ(scan.pixels[j], i);
        EXPECT_NEAR(image.z_m[i], scan.cloud.positions[j].z() - origin.z(), 1e-6) << i;
        const double u = static_cast<double>(i % 64), v = static_cast<double>(i / 64);
        EXPECT_NEAR(image.z_m[i], 0.8 + 0.004 * u + 0.002 * v + 0.03 * std::sin(0.3 * u + 0.2 * v),
                    1e-6)
            << i;
        ++j;
    }
    EXPECT_EQ(j, scan.cloud.size());
    // The fitted camera projects each point back to its pixel.
    for (std::size_t k = 0; k < scan.cloud.size(); k += 97) {
        const std::optional<Eigen::Vector2d> px =
            sensor.project(scan.cloud.positions[k].cast<double>());
        ASSERT_TRUE(px.has_value());
        EXPECT_NEAR(px->x(), scan.pixels[k] % 64, 1e-3);
        EXPECT_NEAR(px->y(), scan.pixels[k] / 64, 1e-3);
    }
}

TEST(FitOrganisedCamera, RefusesAGridThatIsNotAPinholeImage) {
    TempDir dir;
    // The same grid size, points at random positions in front of the sensor.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> xy(-0.5f, 0.5f), depth(1.0f, 2.0f);
    pcl::PointCloud<pcl::PointXYZ> random(64, 48);
    for (std::size_t i = 0; i < random.size(); ++i)
        random[i] = pcl::PointXYZ(xy(rng), xy(rng), depth(rng));
    random.sensor_origin_ = Eigen::Vector4f(0.0f, 0.0f, -0.1f, 0.0f);
    const std::string path = dir.path("random.pcd");
    save_pcd(path, random, PcdFormat::kBinary);
    Scan scan = load_scan(path);
    ASSERT_EQ(scan.cloud.sensors.size(), 1u);
    DepthImage image;
    EXPECT_FALSE(fit_organised_camera(scan, &image));
    EXPECT_FALSE(scan.cloud.sensors.front().intrinsics.has_value());
    EXPECT_FALSE(scan.cloud.sensors.front().has_axis);
    EXPECT_EQ(scan.cloud.sensors.front().image_width, 0u);
    EXPECT_EQ(image.width, 0u);
    EXPECT_TRUE(image.z_m.empty());

    // A pinhole frame is refused too without its one sensor (no VIEWPOINT, no pose).
    const std::string no_viewpoint = dir.path("no_viewpoint.pcd");
    save_pcd(no_viewpoint, pinhole_frame(Eigen::Vector3f::Zero()), PcdFormat::kBinary);
    Scan unposed = load_scan(no_viewpoint);
    ASSERT_FALSE(unposed.cloud.has_sensors());
    EXPECT_FALSE(fit_organised_camera(unposed, nullptr));
    // ... and fitted with its sensor at the origin given by a pose.
    ScanParams posed;
    posed.T_world_scan = Eigen::Isometry3d::Identity();
    Scan with_pose = load_scan(no_viewpoint, posed);
    ASSERT_TRUE(fit_organised_camera(with_pose, nullptr));
    EXPECT_NEAR(with_pose.cloud.sensors.front().intrinsics->fx, 60.0, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// read_scan_header

TEST(ReadScanHeader, ReportsNormalsViewpointAndOrganisation) {
    TempDir dir;
    const std::string normals = dir.path("normals.pcd");
    save_pcd(normals, small_cloud_with_normals(), PcdFormat::kBinaryCompressed);
    ScanHeader h = read_scan_header(normals);
    EXPECT_TRUE(h.normals);
    EXPECT_FALSE(h.viewpoint);  // PCL writes VIEWPOINT 0 0 0 1 0 0 0
    EXPECT_EQ(h.width, 6u);
    EXPECT_EQ(h.height, 1u);
    EXPECT_EQ(h.points, 6u);

    pcl::PointCloud<pcl::PointXYZ> xyz;
    xyz.push_back(pcl::PointXYZ(1.0f, 0.0f, 0.0f));
    xyz.sensor_origin_ = Eigen::Vector4f(10.0f, 20.0f, 30.0f, 0.0f);
    const std::string viewpoint = dir.path("viewpoint.pcd");
    save_pcd(viewpoint, xyz, PcdFormat::kAscii);
    h = read_scan_header(viewpoint);
    EXPECT_FALSE(h.normals);
    EXPECT_TRUE(h.viewpoint);
    EXPECT_EQ(h.viewpoint, load_scan(viewpoint).had_viewpoint);

    const std::string body = "DATA ascii\n1 2 3\n";
    const std::string fields =
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n";
    const std::string identity =
        dir.write("identity.pcd", fields + "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n" + body);
    EXPECT_FALSE(read_scan_header(identity).viewpoint);
    EXPECT_FALSE(load_scan(identity).had_viewpoint);
    const std::string rotated =
        dir.write("rotated.pcd", fields + "VIEWPOINT 0 0 0 0 1 0 0\nPOINTS 1\n" + body);
    EXPECT_TRUE(read_scan_header(rotated).viewpoint);
    EXPECT_TRUE(load_scan(rotated).had_viewpoint);
    const std::string none = dir.write("none.pcd", fields + "POINTS 1\n" + body);
    EXPECT_FALSE(read_scan_header(none).viewpoint);

    pcl::PointCloud<pcl::PointXYZ> grid(4, 3);
    for (std::size_t i = 0; i < grid.size(); ++i) grid[i] = pcl::PointXYZ(1.0f * i, 0.0f, 1.0f);
    const std::string organised = dir.path("organised.pcd");
    save_pcd(organised, grid, PcdFormat::kBinary);
    h = read_scan_header(organised);
    EXPECT_EQ(h.width, 4u);
    EXPECT_EQ(h.height, 3u);
    EXPECT_EQ(h.points, 12u);
}

TEST(ReadScanHeader, ReadsPlyHeadersWithCrlfLineEnds) {
    TempDir dir;
    const std::string crlf = dir.write("crlf.ply",
                                       "ply\r\nformat ascii 1.0\r\ncomment made on Windows\r\n"
                                       "element vertex 2\r\nproperty float x\r\n"
                                       "property float y\r\nproperty float z\r\n"
                                       "property float nx\r\nproperty float ny\r\n"
                                       "property float nz\r\nend_header\r\n"
                                       "0 0 1 0 0 1\r\n1 0 1 0 0 -1\r\n");
    const ScanHeader h = read_scan_header(crlf);
    EXPECT_TRUE(h.normals);
    EXPECT_FALSE(h.viewpoint);
    EXPECT_EQ(h.points, 2u);
    EXPECT_EQ(h.width, 2u);
    EXPECT_EQ(h.height, 1u);
    // The loader accepts the same file.
    const Scan scan = load_scan(crlf);
    ASSERT_EQ(scan.cloud.size(), 2u);
    ASSERT_TRUE(scan.cloud.has_normals());
    EXPECT_EQ(scan.cloud.positions[1], Eigen::Vector3f(1, 0, 1));
    EXPECT_EQ(scan.cloud.normals[1], Eigen::Vector3f(0, 0, -1));

    const std::string xyz = dir.write("xyz.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 1\n"
                                      "property float x\nproperty float y\nproperty float z\n"
                                      "property float nx\nend_header\n1 2 3 4\n");
    EXPECT_FALSE(read_scan_header(xyz).normals);  // a partial triple is not normals
    const std::string other = dir.write("scan.xyz", "1 2 3\n");
    EXPECT_EQ(error_of([&] { read_scan_header(other); }),
              other + ": unknown scan extension '.xyz'; expected .pcd or .ply");
}

}  // namespace
}  // namespace fcgrasp
