#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "pipeline/sources/pose.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const std::string kDataDir = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/bunny_scans";

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ = fs::temp_directory_path() / ("fcgrasp_test_pose_" + std::to_string(::getpid()) +
                                            "_" + std::to_string(counter++));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string write(const std::string& name, const std::string& content) const {
        const std::string path = (dir_ / name).string();
        std::ofstream(path, std::ios::binary) << content;
        return path;
    }

  private:
    fs::path dir_;
};

// The exact message of the InputError that `body` throws, or "" if none.
template <typename Body>
std::string error_of(Body&& body) {
    try {
        body();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(ParsePose, SevenValuesAreTranslationThenQuaternionXyzw) {
    // 90 degrees about z: (qx, qy, qz, qw) = (0, 0, sin 45°, cos 45°), given unnormalised (x2).
    const double s = 2.0 * std::sqrt(0.5);
    const Eigen::Isometry3d T = parse_pose({1.0, 2.0, 3.0, 0.0, 0.0, s, s}, "pose");
    const Eigen::Vector3d world = T * Eigen::Vector3d(1.0, 0.0, 0.0);
    EXPECT_LT((world - Eigen::Vector3d(1.0, 3.0, 3.0)).norm(), 1e-12);
    EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(ParsePose, SixteenValuesAreRowMajor) {
    // Rotation of 90 degrees about x, translation (4, 5, 6).
    const std::vector<double> m = {1, 0, 0, 4, 0, 0, -1, 5, 0, 1, 0, 6, 0, 0, 0, 1};
    const Eigen::Isometry3d T = parse_pose(m, "pose");
    const Eigen::Vector3d world = T * Eigen::Vector3d(0.0, 1.0, 0.0);
    EXPECT_LT((world - Eigen::Vector3d(4.0, 5.0, 7.0)).norm(), 1e-15);
}

TEST(ParsePose, RejectsAWrongCount) {
    EXPECT_EQ(error_of([] {
                  parse_pose({1, 2, 3, 4, 5}, "scans[0].pose");
              }),
              "scans[0].pose: a pose needs 7 values [tx, ty, tz, qx, qy, qz, qw] or 16 values "
              "(row-major 4x4 matrix), got 5");
}

TEST(ParsePose, RejectsAZeroQuaternion) {
    EXPECT_EQ(error_of([] {
                  parse_pose({1, 2, 3, 0, 0, 0, 0}, "pose");
              }),
              "pose: quaternion (qx qy qz qw) = (0 0 0 0) has norm 0; it must be >= 1e-6 (it "
              "is normalised)");
}

TEST(ParsePose, RejectsANonOrthonormalMatrix) {
    const std::vector<double> scaled = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    EXPECT_EQ(error_of([&] { parse_pose(scaled, "pose"); }),
              "pose: the rotation block of the 4x4 pose is not orthonormal (max |RᵀR − I| = 3); "
              "it must be within 1e-6");
}

TEST(ParsePose, RejectsAReflection) {
    const std::vector<double> mirror = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    EXPECT_EQ(error_of([&] { parse_pose(mirror, "pose"); }),
              "pose: the rotation block of the 4x4 pose is a reflection (determinant −1); it "
              "must be a rotation (determinant +1)");
}

TEST(ParsePose, RejectsABadLastRow) {
    const std::vector<double> m = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1};
    EXPECT_EQ(error_of([&] { parse_pose(m, "pose"); }),
              "pose: the last row of the 4x4 pose is (0 0 1 1); it must be (0 0 0 1)");
}

TEST(ParsePose, RejectsNonFiniteValues) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(error_of([&] {
                  parse_pose({0, nan, 0, 0, 0, 0, 1}, "pose");
              }),
              "pose: pose value 1 = nan must be finite");
}

TEST(ReadTumTrajectory, ReadsPosesAndSkipsComments) {
    TempDir dir;
    const std::string path = dir.write("trajectory.txt",
                                       "# ground truth trajectory\n"
                                       "# timestamp tx ty tz qx qy qz qw\n"
                                       "1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 "
                                       "-0.2949 -0.3248\n"
                                       "\n"
                                       "1305031102.211214 1 2 3 0 0 0 1\n");
    const std::vector<TimedPose> poses = read_tum_trajectory(path);
    ASSERT_EQ(poses.size(), 2u);
    EXPECT_DOUBLE_EQ(poses[0].timestamp, 1305031102.175304);
    const Eigen::Quaterniond q = Eigen::Quaterniond(-0.3248, 0.6574, 0.6126, -0.2949).normalized();
    EXPECT_LT((poses[0].T_world_sensor.linear() - q.toRotationMatrix()).norm(), 1e-12);
    EXPECT_LT(
        (poses[0].T_world_sensor.translation() - Eigen::Vector3d(1.3405, 0.6266, 1.6575)).norm(),
        1e-15);
    EXPECT_LT((poses[1].T_world_sensor * Eigen::Vector3d::Zero() - Eigen::Vector3d(1, 2, 3)).norm(),
              1e-15);
}

TEST(ReadTumTrajectory, NamesTheBadLine) {
    TempDir dir;
    const std::string short_line = dir.write("short.txt", "# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 1\n");
    EXPECT_EQ(error_of([&] { read_tum_trajectory(short_line); }),
              short_line + ": line 3: has 6 values; expected 8 (timestamp tx ty tz qx qy qz qw)");
    const std::string zero = dir.write("zero.txt", "1 0 0 0 0 0 0 0\n");
    EXPECT_EQ(error_of([&] { read_tum_trajectory(zero); }),
              zero +
                  ": line 1: quaternion (qx qy qz qw) = (0 0 0 0) has norm 0; it must be "
                  ">= 1e-6 (it is normalised)");
    const std::string word = dir.write("word.txt", "1 0 0 zero 0 0 0 1\n");
    EXPECT_EQ(error_of([&] { read_tum_trajectory(word); }),
              word + ": line 1: 'zero' is not a number");
    const std::string directory = fs::path(word).parent_path().string();
    EXPECT_EQ(error_of([&] { read_tum_trajectory(directory); }),
              directory +
                  ": is not a regular file; expected a TUM trajectory (timestamp tx ty "
                  "tz qx qy qz qw)");
}

TEST(ReadTumTrajectory, RejectsAMissingFile) {
    EXPECT_EQ(error_of([] { read_tum_trajectory("/nonexistent/trajectory.txt"); }),
              "/nonexistent/trajectory.txt: file not found; expected a TUM trajectory "
              "(timestamp tx ty tz qx qy qz qw)");
}

TEST(ReadBunnyConf, ConjugatesTheStoredQuaternions) {
    const std::vector<NamedPose> poses = read_bunny_conf(kDataDir + "/bun.conf");
    ASSERT_EQ(poses.size(), 10u);
    EXPECT_EQ(poses[0].file, "bun000.ply");
    EXPECT_EQ(poses[0].path, kDataDir + "/bun000.ply");
    EXPECT_TRUE(poses[0].T_world_scan.matrix().isIdentity(0.0));
    // bun.conf line 3: bmesh bun045.ply -0.0520211 -0.000383981 -0.0109223 0.00548449
    // -0.294635 -0.0038555 0.955586; world = Rᵀ·p + t.
    EXPECT_EQ(poses[1].file, "bun045.ply");
    const Eigen::Matrix3d R = Eigen::Quaterniond(0.955586, 0.00548449, -0.294635, -0.0038555)
                                  .normalized()
                                  .toRotationMatrix();
    EXPECT_LT((poses[1].T_world_scan.linear() - R.transpose()).norm(), 1e-12);
    EXPECT_LT((poses[1].T_world_scan.translation() -
               Eigen::Vector3d(-0.0520211, -0.000383981, -0.0109223))
                  .norm(),
              1e-15);
    EXPECT_EQ(poses[9].file, "ear_back.ply");
}

TEST(ReadBunnyConf, RejectsUnknownKeywordsAndShortLines) {
    TempDir dir;
    const std::string unknown = dir.write("unknown.conf",
                                          "camera 0 0 0 0 0 0 1\nmesh a.ply 0 0 "
                                          "0 0 0 0 1\n");
    EXPECT_EQ(error_of([&] { read_bunny_conf(unknown); }),
              unknown + ": line 2: unknown keyword 'mesh'; expected 'camera' or 'bmesh'");
    const std::string short_line = dir.write("short.conf", "bmesh a.ply 0 0 0 0 0 1\n");
    EXPECT_EQ(error_of([&] { read_bunny_conf(short_line); }),
              short_line +
                  ": line 1: a bmesh line has 8 entries; expected 9 (bmesh file tx ty "
                  "tz qx qy qz qw)");
}

}  // namespace
}  // namespace fcgrasp
