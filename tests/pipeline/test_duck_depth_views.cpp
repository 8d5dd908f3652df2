// The rendered duck depth sequence (samples/duck_depth_views): fusing its posed frames gives the
// duck, a render → back-project round trip lies on the mesh, the sample's pipeline orients the
// normals inward, and `fcgrasp render-depth` regenerates the sample and rejects bad options.
//
// Regenerate the sample from the repository root with the command in
// samples/duck_depth_views/README.md (one line):
//   build/bin/fcgrasp render-depth samples/duck.ply --units mm -o samples/duck_depth_views
//       --views 12 --width 320 --height 240 --fx 300 --fy 300 --distance 0.25 --seed 1
#include <gtest/gtest.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/render_depth.hpp"
#include "geometry/table_scene.hpp"
#include "geometry/triangle_mesh.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/config.hpp"
#include "pipeline/runner.hpp"
#include "pipeline/sources/depth.hpp"
#include "pipeline/sources/pose.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const std::string kSamples = std::string(FCGRASP_SOURCE_DIR) + "/samples";
const std::string kViews = kSamples + "/duck_depth_views";
constexpr int kNumViews = 12;

std::string frame_path(const std::string& dir, int i) {
    std::ostringstream name;
    name << dir << "/depth_" << std::setw(2) << std::setfill('0') << i << ".png";
    return name.str();
}

pcl::PointXYZ to_pcl(const Eigen::Vector3d& p) {
    return pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                         static_cast<float>(p.z()));
}

/// Exact distances to the duck mesh: the minimum over the faces whose centroids are the
/// kCandidates nearest (an upper bound of the true distance, equal to it when the nearest face is
/// among them, which it is for points near the surface of this finely meshed model).
class DuckMesh {
  public:
    static constexpr int kCandidates = 24;

    DuckMesh() : mesh_(load_mesh(kSamples + "/duck.ply", 0.001)) {
        auto centroids = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
        for (const auto& f : mesh_.faces)
            centroids->push_back(
                to_pcl((mesh_.vertices[f[0]] + mesh_.vertices[f[1]] + mesh_.vertices[f[2]]) / 3.0));
        tree_.setInputCloud(centroids);
    }
    const TriangleMesh& mesh() const { return mesh_; }

    struct Nearest {
        double distance = std::numeric_limits<double>::infinity();
        std::uint32_t face = 0;
    };
    Nearest nearest(const Eigen::Vector3d& p) const {
        std::vector<int> ids(kCandidates);
        std::vector<float> sq(kCandidates);
        tree_.nearestKSearch(to_pcl(p), kCandidates, ids, sq);
        Nearest best;
        for (const int id : ids) {
            const auto& f = mesh_.faces[static_cast<std::size_t>(id)];
            const double d = (p - closest_on_triangle(p, mesh_.vertices[f[0]], mesh_.vertices[f[1]],
                                                      mesh_.vertices[f[2]]))
                                 .norm();
            if (d < best.distance) best = {d, static_cast<std::uint32_t>(id)};
        }
        return best;
    }
    /// The face's unit normal pointing into the duck (its winding is outward: positive volume).
    Eigen::Vector3d inward_normal(std::uint32_t face) const {
        const auto& f = mesh_.faces[face];
        const Eigen::Vector3d& a = mesh_.vertices[f[0]];
        return -(mesh_.vertices[f[1]] - a).cross(mesh_.vertices[f[2]] - a).normalized();
    }

  private:
    TriangleMesh mesh_;
    pcl::KdTreeFLANN<pcl::PointXYZ> tree_;
};

class DuckDepthViews : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { duck_ = new DuckMesh(); }
    static void TearDownTestSuite() {
        delete duck_;
        duck_ = nullptr;
    }
    void SetUp() override {
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_duck_views_" +
                std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    static std::vector<DepthFrame> sample_frames() {
        const std::vector<TimedPose> trajectory = read_tum_trajectory(kViews + "/trajectory.txt");
        EXPECT_EQ(trajectory.size(), static_cast<std::size_t>(kNumViews));
        std::vector<DepthFrame> frames;
        for (int i = 0; i < kNumViews && i < static_cast<int>(trajectory.size()); ++i) {
            DepthFrame f;
            f.depth_path = frame_path(kViews, i);
            f.T_world_camera = trajectory[static_cast<std::size_t>(i)].T_world_sensor;
            frames.push_back(f);
        }
        return frames;
    }

    static DuckMesh* duck_;
    fs::path dir_;
};

DuckMesh* DuckDepthViews::duck_ = nullptr;

TEST_F(DuckDepthViews, TheSampleHasTwelveSmallPosedViewsOfOneCamera) {
    const Intrinsics k = read_intrinsics(kViews + "/intrinsics.json");
    EXPECT_EQ(k.fx, 300.0);
    EXPECT_EQ(k.fy, 300.0);
    EXPECT_EQ(k.cx, 159.5);
    EXPECT_EQ(k.cy, 119.5);
    std::uintmax_t bytes = 0;
    for (const auto& entry : fs::directory_iterator(kViews)) bytes += entry.file_size();
    EXPECT_LT(bytes, 1000000u);
    for (int i = 0; i < kNumViews; ++i) {
        const cv::Mat image = cv::imread(frame_path(kViews, i), cv::IMREAD_UNCHANGED);
        ASSERT_FALSE(image.empty()) << i;
        EXPECT_EQ(image.type(), CV_16UC1);
        EXPECT_EQ(image.cols, 320);
        EXPECT_EQ(image.rows, 240);
        EXPECT_GT(cv::countNonZero(image), 5000) << i;
    }
    const std::vector<TimedPose> trajectory = read_tum_trajectory(kViews + "/trajectory.txt");
    ASSERT_EQ(trajectory.size(), static_cast<std::size_t>(kNumViews));
    for (int i = 0; i < kNumViews; ++i) {
        EXPECT_EQ(trajectory[static_cast<std::size_t>(i)].timestamp, i);
        // Every camera is 0.25 m from the bounding-box centre and looks at it.
        const Eigen::Isometry3d& T = trajectory[static_cast<std::size_t>(i)].T_world_sensor;
        Eigen::Vector3d lo = duck_->mesh().vertices.front(), hi = lo;
        for (const auto& v : duck_->mesh().vertices) {
            lo = lo.cwiseMin(v);
            hi = hi.cwiseMax(v);
        }
        const Eigen::Vector3d centre_camera = T.inverse() * ((lo + hi) / 2.0);
        EXPECT_NEAR(centre_camera.z(), 0.25, 1e-6) << i;
        EXPECT_NEAR(centre_camera.head<2>().norm(), 0.0, 1e-6) << i;
    }
}

TEST_F(DuckDepthViews, FusedFramesLieOnTheDuckAndCoverIt) {
    const std::vector<DepthFrame> frames = sample_frames();
    const Cloud cloud =
        fuse_depth_frames(frames, read_intrinsics(kViews + "/intrinsics.json"), 0.001);
    ASSERT_GT(cloud.size(), 50000u);
    // One camera per frame at its pose, looking along its +z; every point knows its camera.
    ASSERT_EQ(cloud.sensors.size(), frames.size());
    ASSERT_EQ(cloud.sensor_ids.size(), cloud.size());
    ASSERT_TRUE(cloud.has_sensor_axes());
    for (std::size_t s = 0; s < frames.size(); ++s) {
        EXPECT_EQ(cloud.sensors[s].origin(), frames[s].T_world_camera.translation()) << s;
        EXPECT_LT((cloud.sensors[s].axis() - frames[s].T_world_camera.linear().col(2)).norm(),
                  1e-12)
            << s;
    }
    EXPECT_EQ(cloud.sensor_ids.front(), 0u);
    EXPECT_EQ(cloud.sensor_ids.back(), frames.size() - 1);

    double worst = 0.0;
    for (const Eigen::Vector3f& p : cloud.positions)
        worst = std::max(worst, duck_->nearest(p.cast<double>()).distance);
    RecordProperty("worst_distance_mm", std::to_string(worst * 1000.0));
    EXPECT_LT(worst, 0.0015);

    auto fused = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    for (const Eigen::Vector3f& p : cloud.positions) fused->push_back(to_pcl(p.cast<double>()));
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(fused);
    MeshSampleParams mp;
    mp.count = 2000;
    mp.seed = 7;
    const SurfacePoints surface = sample_mesh_surface(duck_->mesh(), mp);
    int covered = 0;
    std::vector<int> ids(1);
    std::vector<float> sq(1);
    for (const Eigen::Vector3d& p : surface.positions) {
        if (tree.nearestKSearch(to_pcl(p), 1, ids, sq) == 1 && sq[0] < 0.003f * 0.003f) ++covered;
    }
    RecordProperty("covered_of_2000", covered);
    EXPECT_GE(covered, 1900) << "of 2000 mesh points have a fused point within 3 mm";
}

TEST_F(DuckDepthViews, RenderedThenBackProjectedPointsLieOnTheMesh) {
    const std::vector<TimedPose> trajectory = read_tum_trajectory(kViews + "/trajectory.txt");
    ASSERT_GE(trajectory.size(), 4u);
    const Eigen::Isometry3d T_world_camera = trajectory[3].T_world_sensor;
    CameraIntrinsics ck;
    ck.fx = 300.0;
    ck.fy = 300.0;
    ck.cx = 159.5;
    ck.cy = 119.5;
    ck.width = 320;
    ck.height = 240;
    const std::vector<float> depth_m = render_depth(duck_->mesh(), ck, T_world_camera);
    cv::Mat image(240, 320, CV_16UC1, cv::Scalar(0));
    for (int v = 0; v < 240; ++v)
        for (int u = 0; u < 320; ++u)
            image.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(
                std::lround(depth_m[static_cast<std::size_t>(v * 320 + u)] / 0.001));
    const std::string png = (dir_ / "view.png").string();
    ASSERT_TRUE(cv::imwrite(png, image));

    std::size_t holes = 0;
    const Cloud cloud = depth_to_cloud(png, Intrinsics{300.0, 300.0, 159.5, 119.5}, 0.001, {},
                                       T_world_camera, nullptr, nullptr, &holes);
    // The cloud holds only the pixels with a reading (all finite); the others are counted.
    std::size_t valid = 0;
    double worst = 0.0;
    for (const Eigen::Vector3f& p : cloud.positions) {
        if (!p.allFinite()) continue;
        ++valid;
        worst = std::max(worst, duck_->nearest(p.cast<double>()).distance);
    }
    EXPECT_EQ(valid, cloud.size());
    EXPECT_EQ(valid, static_cast<std::size_t>(cv::countNonZero(image)));
    EXPECT_EQ(holes, 320u * 240u - valid);
    EXPECT_GT(valid, 5000u);
    RecordProperty("round_trip_worst_mm", std::to_string(worst * 1000.0));
    EXPECT_LT(worst, 0.001);

    // The stored frame is the same rendering: equal to the millimetre, holes included.
    const cv::Mat stored = cv::imread(frame_path(kViews, 3), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(stored.type(), CV_16UC1);
    cv::Mat difference;
    cv::absdiff(stored, image, difference);
    double max_difference = 0.0;
    cv::minMaxLoc(difference, nullptr, &max_difference);
    EXPECT_LE(max_difference, 1.0);
    EXPECT_LE(cv::countNonZero(difference), 20) << "pixels differ from the stored depth_03.png";
}

// The sample's method (viewpoint) and the two graph methods, which also take the cameras'
// positions as evidence. Measured: viewpoint 98.8% of the 4238 fused points before sampling
// (normals within 10° of grazing are a toss-up for it), raycast and consistent 100%.
TEST_F(DuckDepthViews, TheSamplePipelineOrientsTheNormalsInward) {
    ASSERT_GT(duck_->mesh().signed_volume(), 0.0);
    for (const std::string method : {"viewpoint", "raycast", "consistent"}) {
        SCOPED_TRACE(method);
        const PipelineConfig config = load_pipeline_config(
            kSamples + "/duck_depth_views.yaml", {"stages.orient_normals.method=" + method});
        RunOptions options;
        options.grasp = false;
        options.output_dir = (dir_ / ("out_" + method)).string();
        const RunResult result = run_pipeline(config, options);
        const Cloud& cloud = result.cloud;
        ASSERT_EQ(cloud.size(), 1200u);
        ASSERT_TRUE(cloud.normals_inward);
        ASSERT_EQ(cloud.normals.size(), cloud.size());
        const std::vector<float>* confidence = cloud.field(kOrientationConfidenceField);
        ASSERT_NE(confidence, nullptr);
        int inward = 0, confident = 0, confident_inward = 0;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            const DuckMesh::Nearest n = duck_->nearest(cloud.positions[i].cast<double>());
            const bool in = cloud.normals[i].cast<double>().dot(duck_->inward_normal(n.face)) > 0.0;
            inward += in;
            ASSERT_GE((*confidence)[i], 0.0f);
            ASSERT_LE((*confidence)[i], 1.0f);
            if ((*confidence)[i] >= 0.5f) {
                ++confident;
                confident_inward += in;
            }
        }
        RecordProperty("inward_of_1200_" + method, inward);
        std::cout << method << ": " << inward << " of 1200 inward; " << confident_inward << " of "
                  << confident << " with confidence >= 0.5\n";
        if (method == "viewpoint") {
            EXPECT_GE(inward, 1164) << "of 1200 normals point into the duck (97% needed)";
        } else {
            EXPECT_GE(inward, 1194) << "of 1200 normals point into the duck (99.5% needed)";
        }
        // What the confidence promises: the points it vouches for are right (measured: viewpoint
        // 1142 of 1146, raycast and consistent 1200 of 1200).
        EXPECT_GE(confident, 1140);
        EXPECT_GE(confident_inward, 0.995 * confident);
        EXPECT_TRUE(fs::exists(dir_ / ("out_" + method) / "points.pcd"));
    }
}

struct CliRun {
    int code = -1;
    std::string err;
};

CliRun run_cli(const std::string& args, const fs::path& dir) {
    const fs::path err = dir / "stderr.txt";
    const int status = std::system(
        (std::string(FCGRASP_BINARY) + " " + args + " 2>" + err.string() + " >/dev/null").c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

TEST_F(DuckDepthViews, RenderDepthRegeneratesTheSample) {
    const fs::path out = dir_ / "views";
    const CliRun run =
        run_cli("render-depth " + kSamples + "/duck.ply --units mm -o " + out.string() +
                    " --views 12 --width 320 --height 240 --fx 300 --fy 300 "
                    "--distance 0.25 --seed 1 -q",
                dir_);
    ASSERT_EQ(run.code, 0) << run.err;
    for (const char* name : {"trajectory.txt", "intrinsics.json", "README.md"})
        EXPECT_TRUE(fs::exists(out / name)) << name;
    for (int i = 0; i < kNumViews; ++i) {
        const cv::Mat made = cv::imread(frame_path(out.string(), i), cv::IMREAD_UNCHANGED);
        const cv::Mat stored = cv::imread(frame_path(kViews, i), cv::IMREAD_UNCHANGED);
        ASSERT_EQ(made.type(), CV_16UC1) << i;
        cv::Mat difference;
        cv::absdiff(made, stored, difference);
        EXPECT_LE(cv::countNonZero(difference), 20) << "depth_" << i;
    }
    const std::vector<TimedPose> made = read_tum_trajectory((out / "trajectory.txt").string());
    const std::vector<TimedPose> stored = read_tum_trajectory(kViews + "/trajectory.txt");
    ASSERT_EQ(made.size(), stored.size());
    for (std::size_t i = 0; i < made.size(); ++i)
        EXPECT_TRUE(made[i].T_world_sensor.isApprox(stored[i].T_world_sensor, 1e-7)) << i;
    // Nothing is left in the staging folder.
    for (const auto& entry : fs::directory_iterator(out))
        EXPECT_NE(entry.path().filename().string().rfind(".tmp", 0), 0u) << entry.path();
}

TEST_F(DuckDepthViews, RenderDepthRejectsBadOptionsNamingThem) {
    const std::string base =
        "render-depth " + kSamples + "/duck.ply -o " + (dir_ / "bad").string() + " ";
    const std::pair<std::string, std::string> cases[] = {
        {"--units cm", "fcgrasp: error: --units: 'cm' must be m or mm"},
        {"--units mm --views 0", "fcgrasp: error: --views: = 0 must be in [1, 1000]"},
        {"--units mm --width 0", "fcgrasp: error: --width: = 0 must be in [1, 8192]"},
        {"--units mm --height -2", "fcgrasp: error: --height: = -2 must be in [1, 8192]"},
        {"--units mm --fx 0", "fcgrasp: error: --fx: = 0 must be finite and > 0"},
        {"--units mm --fy -1", "fcgrasp: error: --fy: = -1 must be finite and > 0"},
        {"--units mm --distance 0", "fcgrasp: error: --distance: = 0 must be finite and > 0"},
        {"--units mm --distance 0.1",
         "fcgrasp: error: --distance: = 0.1 m: the mesh's bounding sphere (radius 0.064 m) "
         "does not fit in the view; use >= 0.173 m or a smaller --fx/--fy"},
        {"--units mm --camera-height 0.3",
         "fcgrasp: error: --camera-height: --camera-height, --look-at-height and --azimuth place "
         "--table cameras: give --table too"},
        {"--units mm --table --camera-height 0",
         "fcgrasp: error: --camera-height: = 0 must be finite and > 0 (metres)"},
    };
    for (const auto& [args, expected] : cases) {
        const CliRun run = run_cli(base + args, dir_);
        EXPECT_EQ(run.code, 2) << args;
        EXPECT_EQ(run.err, expected + "\n") << args;
    }
    EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

// Issue 10: --table stands the duck on a table and places the cameras around it at a height:
// every view sees the table and the duck, each camera sits at the height and distance asked for,
// looking down at the duck's mid-height, and the duck's lowest point lies on the table (z = 0).
TEST_F(DuckDepthViews, RenderDepthOnATable) {
    const fs::path out = dir_ / "table";
    const CliRun run =
        run_cli("render-depth " + kSamples + "/duck.ply --units mm -o " + out.string() +
                    " --table --views 4 --distance 0.45 --camera-height 0.35 "
                    "--width 320 --height 240 --fx 260 --fy 260 -q",
                dir_);
    ASSERT_EQ(run.code, 0) << run.err;
    const std::vector<TimedPose> poses = read_tum_trajectory((out / "trajectory.txt").string());
    ASSERT_EQ(poses.size(), 4u);
    const double half_height = 0.0428485;  // the LineMOD duck's bounding box: +-42.8485 mm in z
    for (int i = 0; i < 4; ++i) {
        const Eigen::Isometry3d& T = poses[static_cast<std::size_t>(i)].T_world_sensor;
        EXPECT_NEAR(T.translation().z(), 0.35, 1e-6) << i;
        EXPECT_NEAR(T.translation().head<2>().norm(), 0.45, 1e-6) << i;
        const Eigen::Vector3d to = Eigen::Vector3d(0, 0, half_height) - T.translation();
        EXPECT_NEAR(T.linear().col(2).dot(to.normalized()), 1.0, 1e-6) << i;
        const cv::Mat depth = cv::imread(frame_path(out.string(), i), cv::IMREAD_UNCHANGED);
        ASSERT_EQ(depth.type(), CV_16UC1);
        // The table fills the bottom corners; the duck (nearer than the table behind it) the
        // centre.
        EXPECT_GT(depth.at<std::uint16_t>(depth.rows - 1, 0), 0) << i;
        const std::uint16_t centre = depth.at<std::uint16_t>(depth.rows / 2, depth.cols / 2);
        EXPECT_GT(centre, 0) << i;
        EXPECT_LT(centre, 1000.0 * to.norm()) << i;
    }
    std::ifstream readme(out / "README.md");
    const std::string text((std::istreambuf_iterator<char>(readme)), {});
    EXPECT_NE(text.find("--table --camera-height 0.35"), std::string::npos) << text;
}

}  // namespace
}  // namespace fcgrasp
