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
    const Cloud cloud = depth_to_cloud(kKinectDepth, kKinect, 0.001);
    pcl::PointCloud<pcl::PointXYZ> reference;
    ASSERT_EQ(pcl::io::loadPCDFile(kKinectCloud, reference), 0);
    ASSERT_EQ(reference.width, 640u);
    ASSERT_EQ(reference.height, 480u);
    EXPECT_EQ(cloud.width, 640u);
    EXPECT_EQ(cloud.height, 480u);
    ASSERT_EQ(cloud.size(), reference.size());
    std::size_t finite = 0, mask_mismatches = 0;
    double max_error = 0.0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const pcl::PointXYZ& r = reference[i];
        const bool reference_valid = std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z);
        const bool valid = cloud.positions[i].allFinite();
        if (valid != reference_valid) ++mask_mismatches;
        if (!valid || !reference_valid) continue;
        ++finite;
        max_error = std::max(
            max_error, (cloud.positions[i] - Eigen::Vector3d(r.x, r.y, r.z)).cwiseAbs().maxCoeff());
    }
    EXPECT_EQ(mask_mismatches, 0u);
    EXPECT_EQ(finite, 271575u);  // tests/data/SOURCE.md
    EXPECT_LT(max_error, 1e-6);
    std::cout << "max |Δ| to PCL's cloud: " << max_error << " m\n";
    ASSERT_EQ(cloud.sensor_origins.size(), cloud.size());
    EXPECT_EQ(cloud.sensor_origins.back(), Eigen::Vector3d::Zero());
    EXPECT_FALSE(cloud.has_normals());
}

TEST(DepthToCloud, BackProjectsWithThePoseAndGivesTheCameraAsSensorOrigin) {
    TempDir dir;
    const std::string path = dir.image("depth.png", small_depth());
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.5, 0.0, 2.0);
    const Intrinsics intrinsics{2.0, 4.0, 1.5, 1.0};
    const Cloud cloud = depth_to_cloud(path, intrinsics, 0.001, std::nullopt, T);
    ASSERT_EQ(cloud.size(), 12u);
    EXPECT_EQ(cloud.width, 4u);
    EXPECT_EQ(cloud.height, 3u);
    EXPECT_TRUE(std::isnan(cloud.positions[1].x()));
    // Pixel (u, v) = (3, 2): z = 1, x = (3 − 1.5)/2 = 0.75, y = (2 − 1)/4 = 0.25.
    EXPECT_LT((cloud.positions[11] - T * Eigen::Vector3d(0.75, 0.25, 1.0)).norm(), 1e-15);
    EXPECT_LT((cloud.positions[11] - Eigen::Vector3d(0.25, 0.75, 3.0)).norm(), 1e-15);
    EXPECT_EQ(cloud.sensor_origins[1], T.translation());
    EXPECT_EQ(cloud.sensor_origins[11], T.translation());
}

TEST(DepthToCloud, MaskRemovesMaskedPixels) {
    TempDir dir;
    const std::string depth = dir.image("depth.png", small_depth());
    cv::Mat mask(3, 4, CV_8UC1, cv::Scalar(255));
    mask.col(0).setTo(0);
    mask.at<std::uint8_t>(2, 3) = 0;
    const std::string mask_path = dir.image("mask.png", mask);
    const Cloud all = depth_to_cloud(depth, kKinect);
    const Cloud masked = depth_to_cloud(depth, kKinect, 0.001, mask_path);
    ASSERT_EQ(masked.size(), 12u);
    EXPECT_EQ(masked.height, 3u);
    for (int v = 0; v < 3; ++v) {
        for (int u = 0; u < 4; ++u) {
            const std::size_t i = static_cast<std::size_t>(v * 4 + u);
            const bool kept = mask.at<std::uint8_t>(v, u) != 0 && !(u == 1 && v == 0);
            EXPECT_EQ(masked.positions[i].allFinite(), kept) << u << " " << v;
            if (kept) {
                EXPECT_EQ(masked.positions[i], all.positions[i]);
            }
        }
    }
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
    const Cloud cloud = depth_to_cloud(path, {1.0, 1.0, 0.0, 0.0}, 0.5);
    ASSERT_EQ(cloud.size(), 6u);
    EXPECT_TRUE(std::isnan(cloud.positions[0].z()));
    EXPECT_TRUE(std::isnan(cloud.positions[5].z()));
    EXPECT_EQ(cloud.positions[4], Eigen::Vector3d(1.25, 1.25, 1.25));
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
    const Cloud fused = fuse_depth_frames({first, second}, {1.0, 1.0, 0.0, 0.0});
    ASSERT_EQ(fused.size(), 22u);
    EXPECT_EQ(fused.height, 1u);
    EXPECT_EQ(fused.width, 22u);
    EXPECT_EQ(fused.positions[0], Eigen::Vector3d(0.0, 0.0, 1.0));
    EXPECT_EQ(fused.positions[11], Eigen::Vector3d(0.0, 0.0, 0.0));
    EXPECT_EQ(fused.sensor_origins[10], Eigen::Vector3d::Zero());
    EXPECT_EQ(fused.sensor_origins[11], Eigen::Vector3d(0.0, 0.0, -1.0));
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
              "CameraInfo YAML or JSON)");
}

}  // namespace
}  // namespace fcgrasp
