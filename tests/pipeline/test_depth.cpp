#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "pipeline/sources/depth.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const std::string kKinectDir = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/kinect_depth";
const std::string kKinectDepth = kKinectDir + "/frame_20121214T142255.814212_depth.tiff";
const std::string kKinectCloud = kKinectDir + "/frame_20121214T142255.814212_xyz.pcd";
const Intrinsics kKinect{525.0, 525.0, 320.0, 240.0};

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ = fs::temp_directory_path() / ("fcgrasp_test_depth_" + std::to_string(::getpid()) +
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
    std::string image(const std::string& name, const cv::Mat& image) const {
        EXPECT_TRUE(cv::imwrite(path(name), image)) << name;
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

// A 4 x 3 depth image of 1000 mm with the pixel (u, v) = (1, 0) invalid.
cv::Mat small_depth() {
    cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(1000));
    depth.at<std::uint16_t>(0, 1) = 0;
    return depth;
}

TEST(DepthToCloud, ReproducesPclsCloudOfARealKinectFrame) {
    DepthImage image;
    std::size_t holes = 0;
    const Cloud cloud = depth_to_cloud(kKinectDepth, kKinect, 0.001, std::nullopt, std::nullopt,
                                       nullptr, &image, &holes);
    pcl::PointCloud<pcl::PointXYZ> reference;
    ASSERT_EQ(pcl::io::loadPCDFile(kKinectCloud, reference), 0);
    ASSERT_EQ(reference.width, 640u);
    ASSERT_EQ(reference.height, 480u);
    // The image size is the camera's (and the z image's); the cloud holds the valid pixels only.
    EXPECT_EQ(image.width, 640u);
    EXPECT_EQ(image.height, 480u);
    ASSERT_EQ(image.z_m.size(), reference.size());
    EXPECT_EQ(cloud.size() + holes, reference.size());
    // Walk the reference in row-major order: its valid points are the cloud's, in order, and
    // its NaN points are exactly the pixels without a reading.
    std::size_t finite = 0, mask_mismatches = 0;
    double max_error = 0.0, max_coordinate = 0.0;
    for (std::size_t i = 0; i < reference.size(); ++i) {
        const pcl::PointXYZ& r = reference[i];
        const bool reference_valid = std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z);
        const bool valid = image.z_m[i] > 0.0f;
        if (valid != reference_valid) ++mask_mismatches;
        if (!valid || !reference_valid) continue;
        if (finite >= cloud.size()) break;
        const Eigen::Vector3d p = cloud.positions[finite].cast<double>();
        ++finite;
        max_error = std::max(max_error, (p - Eigen::Vector3d(r.x, r.y, r.z)).cwiseAbs().maxCoeff());
        max_coordinate = std::max(max_coordinate, p.cwiseAbs().maxCoeff());
    }
    EXPECT_EQ(mask_mismatches, 0u);
    EXPECT_EQ(finite, 271575u);  // tests/data/SOURCE.md
    EXPECT_EQ(cloud.size(), 271575u);
    EXPECT_EQ(holes, 640u * 480u - 271575u);
    for (const Eigen::Vector3f& p : cloud.positions) ASSERT_TRUE(p.allFinite());
    // Both clouds are float32 (PCL's computed its own way): 1e-6 m is a few float ulps at the
    // largest coordinate (about 1.7 m), so the bound stays as it was with double positions.
    EXPECT_LT(max_error, 1e-6);
    std::cout << "max |Δ| to PCL's cloud: " << max_error << " m (largest coordinate "
              << max_coordinate << " m)\n";
    // One sensor, the camera at the origin looking along +z, with the frame's intrinsics.
    ASSERT_EQ(cloud.sensors.size(), 1u);
    EXPECT_TRUE(cloud.sensor_ids.empty());
    const Sensor& camera = cloud.sensors[0];
    EXPECT_EQ(camera.origin(), Eigen::Vector3d::Zero());
    EXPECT_TRUE(camera.has_axis);
    EXPECT_TRUE(cloud.has_sensor_axes());
    EXPECT_EQ(camera.axis(), Eigen::Vector3d::UnitZ());
    ASSERT_TRUE(camera.intrinsics.has_value());
    EXPECT_EQ(camera.intrinsics->fx, kKinect.fx);
    EXPECT_EQ(camera.intrinsics->cy, kKinect.cy);
    EXPECT_EQ(camera.image_width, 640u);
    EXPECT_EQ(camera.image_height, 480u);
    EXPECT_FALSE(cloud.has_normals());
}

TEST(DepthToCloud, BackProjectsWithThePoseAndGivesTheCameraAsSensor) {
    TempDir dir;
    const std::string path = dir.image("depth.png", small_depth());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.5, 0.0, 2.0);
    const Intrinsics intrinsics{2.0, 4.0, 1.5, 1.0};
    DepthImage image;
    std::size_t holes = 0;
    const Cloud cloud =
        depth_to_cloud(path, intrinsics, 0.001, std::nullopt, T, nullptr, &image, &holes);
    // 12 pixels, of which (u, v) = (1, 0) has no reading: 11 points, 1 hole.
    ASSERT_EQ(cloud.size(), 11u);
    EXPECT_EQ(holes, 1u);
    EXPECT_EQ(image.width, 4u);
    EXPECT_EQ(image.height, 3u);
    ASSERT_EQ(image.z_m.size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) EXPECT_FLOAT_EQ(image.z_m[i], i == 1 ? 0.0f : 1.0f) << i;
    // Float32 positions near (0.25, 0.75, 3) m: 1e-6 where double allowed 1e-15.
    // Point 1 is pixel (2, 0), the one after the hole: z = 1, x = (2 − 1.5)/2, y = (0 − 1)/4.
    EXPECT_LT((cloud.positions[1].cast<double>() - T * Eigen::Vector3d(0.25, -0.25, 1.0)).norm(),
              1e-6);
    // Pixel (u, v) = (3, 2), the last point: z = 1, x = (3 − 1.5)/2 = 0.75, y = (2 − 1)/4 = 0.25.
    EXPECT_LT((cloud.positions[10].cast<double>() - T * Eigen::Vector3d(0.75, 0.25, 1.0)).norm(),
              1e-6);
    EXPECT_LT((cloud.positions[10].cast<double>() - Eigen::Vector3d(0.25, 0.75, 3.0)).norm(), 1e-6);
    ASSERT_EQ(cloud.sensors.size(), 1u);
    EXPECT_TRUE(cloud.sensor_ids.empty());
    EXPECT_EQ(cloud.sensor_of(0).origin(), T.translation());
    EXPECT_EQ(cloud.sensor_of(10).origin(), T.translation());
    EXPECT_TRUE(cloud.sensors[0].has_axis);
    EXPECT_LT((cloud.sensors[0].axis() - T.linear().col(2)).norm(), 1e-15);
    EXPECT_EQ(cloud.sensors[0].image_width, 4u);
    EXPECT_EQ(cloud.sensors[0].image_height, 3u);
    ASSERT_TRUE(cloud.sensors[0].intrinsics.has_value());
    EXPECT_EQ(cloud.sensors[0].intrinsics->fy, 4.0);
    EXPECT_EQ(cloud.sensors[0].intrinsics->cx, 1.5);
}

TEST(DepthToCloud, MaskRemovesMaskedPixels) {
    TempDir dir;
    const std::string depth = dir.image("depth.png", small_depth());
    cv::Mat mask(3, 4, CV_8UC1, cv::Scalar(255));
    mask.col(0).setTo(0);
    mask.at<std::uint8_t>(2, 3) = 0;
    const std::string mask_path = dir.image("mask.png", mask);
    const Cloud all = depth_to_cloud(depth, kKinect);
    std::size_t holes = 0;
    const Cloud masked =
        depth_to_cloud(depth, kKinect, 0.001, mask_path, std::nullopt, nullptr, nullptr, &holes);
    ASSERT_EQ(all.size(), 11u);
    // 12 pixels − 1 without a reading − 3 (column 0) − 1 ((3, 2)) masked.
    ASSERT_EQ(masked.size(), 7u);
    EXPECT_EQ(holes, 5u);
    EXPECT_EQ(masked.sensors.at(0).image_height, 3u);
    // Both clouds hold their kept pixels in row-major order: walk the image and match them up.
    std::size_t in_all = 0, in_masked = 0;
    for (int v = 0; v < 3; ++v) {
        for (int u = 0; u < 4; ++u) {
            if (u == 1 && v == 0) continue;  // no reading: in neither cloud
            const bool kept = mask.at<std::uint8_t>(v, u) != 0;
            if (kept) {
                ASSERT_LT(in_masked, masked.size());
                EXPECT_EQ(masked.positions[in_masked], all.positions[in_all]) << u << " " << v;
                ++in_masked;
            }
            ++in_all;
        }
    }
    EXPECT_EQ(in_masked, masked.size());
    EXPECT_EQ(in_all, all.size());
}

TEST(DepthToCloud, RejectsAMaskOfAnotherSizeOrType) {
    TempDir dir;
    const std::string depth = dir.image("depth.png", small_depth());
    const std::string big = dir.image("big.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
    EXPECT_EQ(error_of([&] { depth_to_cloud(depth, kKinect, 0.001, big); }),
              big + ": the mask is 4x4 but the depth image " + depth +
                  " is 4x3; they must be the same size");
    const std::string rgb = dir.image("rgb.png", cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 1, 1)));
    EXPECT_EQ(error_of([&] { depth_to_cloud(depth, kKinect, 0.001, rgb); }),
              rgb + ": 8-bit single-channel mask expected, got 8-bit 3-channel");
}

TEST(DepthToCloud, ReadsFloatDepthInMetres) {
    TempDir dir;
    cv::Mat depth(2, 3, CV_32FC1, cv::Scalar(1.25f));
    depth.at<float>(1, 2) = 0.0f;
    depth.at<float>(0, 0) = std::numeric_limits<float>::quiet_NaN();
    const std::string path = dir.image("depth.tiff", depth);
    ASSERT_EQ(cv::imread(path, cv::IMREAD_UNCHANGED).type(), CV_32FC1);
    // depth_scale is ignored for float images.
    DepthImage image;
    std::size_t holes = 0;
    const Cloud cloud = depth_to_cloud(path, {1.0, 1.0, 0.0, 0.0}, 0.5, std::nullopt, std::nullopt,
                                       nullptr, &image, &holes);
    // Pixels 0 (NaN) and 5 (zero) give no point.
    ASSERT_EQ(cloud.size(), 4u);
    EXPECT_EQ(holes, 2u);
    ASSERT_EQ(image.z_m.size(), 6u);
    EXPECT_EQ(image.z_m[0], 0.0f);
    EXPECT_EQ(image.z_m[5], 0.0f);
    EXPECT_EQ(image.z_m[4], 1.25f);
    // Pixel 4, (u, v) = (1, 1), is the last valid one.
    EXPECT_EQ(cloud.positions[3], Eigen::Vector3f(1.25f, 1.25f, 1.25f));
}

TEST(DepthToCloud, RefusesEightBitAndColourImages) {
    TempDir dir;
    const std::string gray = dir.image("gray.png", cv::Mat(3, 4, CV_8UC1, cv::Scalar(7)));
    EXPECT_EQ(error_of([&] { depth_to_cloud(gray, kKinect); }),
              gray +
                  ": 16-bit or 32-bit float single-channel image expected, got 8-bit "
                  "1-channel");
    const std::string rgb = dir.image("rgb.png", cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
    EXPECT_EQ(error_of([&] { depth_to_cloud(rgb, kKinect); }),
              rgb +
                  ": 16-bit or 32-bit float single-channel image expected, got 8-bit "
                  "3-channel");
    const std::string rgb16 = dir.image("rgb16.png", cv::Mat(3, 4, CV_16UC3, cv::Scalar(1, 2, 3)));
    EXPECT_EQ(error_of([&] { depth_to_cloud(rgb16, kKinect); }),
              rgb16 +
                  ": 16-bit or 32-bit float single-channel image expected, got 16-bit "
                  "3-channel");
}

TEST(DepthToCloud, RejectsMissingAndUndecodableFiles) {
    EXPECT_EQ(error_of([] { depth_to_cloud("/nonexistent/depth.png", kKinect); }),
              "/nonexistent/depth.png: file not found; expected a depth image (16-bit or 32-bit "
              "float single-channel PNG/TIFF)");
    TempDir dir;
    const std::string text = dir.write("depth.png", "not an image");
    EXPECT_EQ(error_of([&] { depth_to_cloud(text, kKinect); }),
              text +
                  ": cannot be decoded as an image; expected a depth image (16-bit or 32-bit "
                  "float single-channel PNG/TIFF)");
}

TEST(DepthToCloud, RejectsBadIntrinsicsAndScale) {
    EXPECT_EQ(error_of([] {
                  depth_to_cloud(kKinectDepth, {0.0, 525.0, 320.0, 240.0});
              }),
              "intrinsics.fx: = 0 must be finite and > 0 (pixels)");
    EXPECT_EQ(error_of([] {
                  depth_to_cloud(kKinectDepth, {525.0, -1.0, 320.0, 240.0});
              }),
              "intrinsics.fy: = -1 must be finite and > 0 (pixels)");
    EXPECT_EQ(error_of([] {
                  depth_to_cloud(kKinectDepth,
                                 {525.0, 525.0, std::numeric_limits<double>::infinity(), 240.0});
              }),
              "intrinsics.cx: = inf must be finite (pixels)");
    EXPECT_EQ(error_of([] { depth_to_cloud(kKinectDepth, kKinect, 0.0); }),
              "depth_scale: = 0 must be finite and > 0 (metres per depth unit, e.g. 0.001 for "
              "millimetres)");
}

TEST(FuseDepthFrames, ConcatenatesPosedFramesWithoutHoles) {
    TempDir dir;
    const std::string depth = dir.image("depth.png", small_depth());
    DepthFrame first{depth, std::nullopt, Eigen::Isometry3d::Identity()};
    DepthFrame second = first;
    second.T_world_camera.translation() = Eigen::Vector3d(0.0, 0.0, -1.0);
    std::vector<DepthImage> images;
    std::size_t holes = 0;
    const Cloud fused =
        fuse_depth_frames({first, second}, {1.0, 1.0, 0.0, 0.0}, 0.001, nullptr, &images, &holes);
    ASSERT_EQ(fused.size(), 22u);
    EXPECT_EQ(holes, 2u);
    for (const Eigen::Vector3f& p : fused.positions) EXPECT_TRUE(p.allFinite());
    EXPECT_EQ(fused.positions[0], Eigen::Vector3f(0.0f, 0.0f, 1.0f));
    EXPECT_EQ(fused.positions[11], Eigen::Vector3f(0.0f, 0.0f, 0.0f));
    // One sensor per frame, the points' ids saying which.
    ASSERT_EQ(fused.sensors.size(), 2u);
    ASSERT_EQ(fused.sensor_ids.size(), 22u);
    EXPECT_EQ(fused.sensor_ids[10], 0u);
    EXPECT_EQ(fused.sensor_ids[11], 1u);
    EXPECT_EQ(fused.sensor_of(10).origin(), Eigen::Vector3d::Zero());
    EXPECT_EQ(fused.sensor_of(11).origin(), Eigen::Vector3d(0.0, 0.0, -1.0));
    EXPECT_TRUE(fused.has_sensor_axes());
    ASSERT_EQ(images.size(), 2u);
    EXPECT_EQ(images[0].sensor, 0u);
    EXPECT_EQ(images[1].sensor, 1u);
    EXPECT_EQ(images[1].z_m.size(), 12u);
    EXPECT_EQ(images[1].z_m[1], 0.0f);
}

TEST(DepthToCloud, CutAppliesTheDepthRangeAtThePixelAndCountsNearAndFar) {
    TempDir dir;
    cv::Mat depth(1, 4, CV_16UC1, cv::Scalar(0));
    depth.at<std::uint16_t>(0, 0) = 500;   // near
    depth.at<std::uint16_t>(0, 1) = 1000;  // kept
    depth.at<std::uint16_t>(0, 2) = 3000;  // far
    const std::string path = dir.image("depth.png", depth);
    DepthCut cut;
    cut.min_m = 0.8;
    cut.max_m = 2.0;
    DepthImage image;
    std::size_t holes = 0;
    const Cloud cloud = depth_to_cloud(path, {1.0, 1.0, 0.0, 0.0}, 0.001, std::nullopt,
                                       std::nullopt, &cut, &image, &holes);
    ASSERT_EQ(cloud.size(), 1u);
    EXPECT_LT((cloud.positions[0] - Eigen::Vector3f(1.0f, 0.0f, 1.0f)).norm(), 1e-6f);
    EXPECT_EQ(cut.near, 1u);
    EXPECT_EQ(cut.far, 1u);
    EXPECT_EQ(holes, 1u);
    // The z image keeps the readings outside the range (z = d·depth_scale in float32).
    ASSERT_EQ(image.z_m.size(), 4u);
    EXPECT_FLOAT_EQ(image.z_m[0], 0.5f);
    EXPECT_FLOAT_EQ(image.z_m[1], 1.0f);
    EXPECT_FLOAT_EQ(image.z_m[2], 3.0f);
    EXPECT_EQ(image.z_m[3], 0.0f);
}

// ---------------------------------------------------------------------------------------------
// read_intrinsics

TEST(ReadIntrinsics, ReadsRosCameraInfoYaml) {
    TempDir dir;
    // As written by `rostopic echo -n 1 /camera/depth/camera_info`.
    const std::string ros1 = dir.write("camera_info.yaml",
                                       "header:\n  seq: 1\n  frame_id: camera_depth_optical_frame\n"
                                       "height: 480\nwidth: 640\ndistortion_model: plumb_bob\n"
                                       "D: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
                                       "K: [525.0, 0.0, 319.5, 0.0, 526.5, 239.5, 0.0, 0.0, 1.0]\n"
                                       "R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
                                       "P: [525.0, 0.0, 319.5, 0.0, 0.0, 526.5, 239.5, 0.0, 0.0, "
                                       "0.0, 1.0, 0.0]\n---\n");
    const Intrinsics a = read_intrinsics(ros1);
    EXPECT_EQ(a.fx, 525.0);
    EXPECT_EQ(a.fy, 526.5);
    EXPECT_EQ(a.cx, 319.5);
    EXPECT_EQ(a.cy, 239.5);

    const std::string ros2 = dir.write("ros2.yml",
                                       "k:\n- 600\n- 0\n- 320\n- 0\n- 601\n- 240\n"
                                       "- 0\n- 0\n- 1\n");
    EXPECT_EQ(read_intrinsics(ros2).fy, 601.0);

    // camera_calibration's format.
    const std::string calibration =
        dir.write("calibration.yaml",
                  "image_width: 640\nimage_height: 480\ncamera_name: depth\ncamera_matrix:\n"
                  "  rows: 3\n  cols: 3\n  data: [570.3, 0, 314.5, 0, 570.3, 235.5, 0, 0, 1]\n");
    const Intrinsics c = read_intrinsics(calibration);
    EXPECT_EQ(c.fx, 570.3);
    EXPECT_EQ(c.cy, 235.5);
}

TEST(ReadIntrinsics, ReadsJson) {
    TempDir dir;
    const std::string plain =
        dir.write("camera.json", R"({"fx": 525, "fy": 525, "cx": 320, "cy": 240})");
    const Intrinsics a = read_intrinsics(plain);
    EXPECT_EQ(a.fx, 525.0);
    EXPECT_EQ(a.cx, 320.0);
    // LineMOD / BOP camera.json.
    const std::string bop = dir.write(
        "bop.json", R"({"cam_K": [572.4114, 0.0, 325.2611, 0.0, 573.57043, 242.04899, 0.0, )"
                    R"(0.0, 1.0], "depth_scale": 1.0})");
    const Intrinsics b = read_intrinsics(bop);
    EXPECT_EQ(b.fx, 572.4114);
    EXPECT_EQ(b.fy, 573.57043);
    EXPECT_EQ(b.cx, 325.2611);
    EXPECT_EQ(b.cy, 242.04899);
    // Open3D PinholeCameraIntrinsic, column-major.
    const std::string open3d = dir.write(
        "open3d.json", R"({"width": 640, "height": 480, "intrinsic_matrix": [525.0, 0, 0, 0, )"
                       R"(525.0, 0, 319.5, 239.5, 1]})");
    const Intrinsics c = read_intrinsics(open3d);
    EXPECT_EQ(c.cx, 319.5);
    EXPECT_EQ(c.cy, 239.5);
}

TEST(ReadIntrinsics, ReadsPclGrabberXmlAndBopDepthScales) {
    const std::string data = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/";
    const IntrinsicsFile xml =
        read_intrinsics_file(data + "kinect_depth/frame_20121214T142255.814212.xml");
    EXPECT_EQ(xml.intrinsics.fx, 525.0);
    EXPECT_EQ(xml.intrinsics.fy, 525.0);
    EXPECT_EQ(xml.intrinsics.cx, 320.0);
    EXPECT_EQ(xml.intrinsics.cy, 240.0);
    ASSERT_TRUE(xml.depth_scale_m.has_value());
    EXPECT_EQ(*xml.depth_scale_m, 0.001);
    // BOP camera.json: depth_scale is millimetres per unit.
    const IntrinsicsFile bop = read_intrinsics_file(data + "linemod/camera.json");
    EXPECT_EQ(bop.intrinsics.fx, 572.4114);
    ASSERT_TRUE(bop.depth_scale_m.has_value());
    EXPECT_DOUBLE_EQ(*bop.depth_scale_m, 0.001);
    // Open3D's camera JSON (column-major) has no depth scale.
    const IntrinsicsFile o3d = read_intrinsics_file(data + "open3d_rgbd/camera_primesense.json");
    EXPECT_EQ(o3d.intrinsics.cx, 319.5);
    EXPECT_FALSE(o3d.depth_scale_m.has_value());
}

TEST(ReadIntrinsics, RejectsBadFiles) {
    TempDir dir;
    const std::string none = dir.write("none.yaml", "width: 640\n");
    EXPECT_EQ(error_of([&] { read_intrinsics(none); }),
              none +
                  ": no intrinsics found; expected fx fy cx cy, K, k, cam_K, "
                  "camera_matrix.data or intrinsic_matrix");
    const std::string zero = dir.write("zero.json", R"({"fx": 0, "fy": 525, "cx": 1, "cy": 1})");
    EXPECT_EQ(error_of([&] { read_intrinsics(zero); }),
              zero + ": intrinsics.fx = 0 must be finite and > 0 (pixels)");
    const std::string eight = dir.write("eight.yaml", "K: [1, 0, 0, 0, 1, 0, 0, 0]\n");
    EXPECT_EQ(error_of([&] { read_intrinsics(eight); }),
              eight +
                  ": K must be a list of 9 numbers (3x3 camera matrix), got "
                  "[1.0,0.0,0.0,0.0,1.0,0.0,0.0,0.0]");
    const std::string skew = dir.write("skew.yaml", "K: [500, 2, 320, 0, 500, 240, 0, 0, 1]\n");
    EXPECT_EQ(error_of([&] { read_intrinsics(skew); }),
              skew +
                  ": K = [500 2 320 0 500 240 0 0 1] is not a camera matrix [fx 0 cx; 0 fy "
                  "cy; 0 0 1] (skew and the last row must be exact)");
    const std::string word = dir.write("word.json", R"({"fx": "big", "fy": 1, "cx": 1, "cy": 1})");
    EXPECT_EQ(error_of([&] { read_intrinsics(word); }), word + ": fx = \"big\" must be a number");
    const std::string broken = dir.write("broken.json", "{\"fx\": ");
    EXPECT_EQ(error_of([&] { read_intrinsics(broken); }).rfind(broken + ": is not valid JSON", 0),
              0u);
    EXPECT_EQ(error_of([] { read_intrinsics("/nonexistent/camera.yaml"); }),
              "/nonexistent/camera.yaml: file not found; expected camera intrinsics (ROS "
              "CameraInfo YAML, JSON or PCL grabber XML)");
}

}  // namespace
}  // namespace fcgrasp
