// End-to-end tests of `fcgrasp run` on the sample configs, and of its bad-input paths.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "grasp/force_closure.hpp"
#include "pipeline/io/grasp_json.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class RunTest : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_run_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    /// Runs the binary; returns the exit code and keeps stderr's last line.
    int run(const std::string& args) {
        const std::string err = (dir_ / "stderr.txt").string();
        const int status = std::system(
            (std::string(FCGRASP_BINARY) + " " + args + " 2>" + err + " >/dev/null").c_str());
        std::ifstream in(err);
        last_line_.clear();
        for (std::string line; std::getline(in, line);)
            if (!line.empty()) last_line_ = line;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::string sample(const std::string& name) const {
        return std::string(FCGRASP_SOURCE_DIR) + "/samples/" + name;
    }
    std::string write_config(const std::string& text) const {
        const std::string path = (dir_ / "config.yaml").string();
        std::ofstream(path) << text;
        return path;
    }
    /// Checks the output set and returns grasps.json.
    nlohmann::json check_outputs(const fs::path& out) const {
        for (const char* f : {"points.pcd", "config.resolved.yaml", "stages.json", "grasps.json"})
            EXPECT_TRUE(fs::exists(out / f)) << f;
        for (const auto& e : fs::directory_iterator(out))
            EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << e.path();
        const auto stages = read_json((out / "stages.json").string());
        EXPECT_TRUE(stages["source"]["points"].get<int>() > 0);
        const auto grasps = read_json((out / "grasps.json").string());
        EXPECT_EQ(grasps["format"], "fcgrasp.grasps/1");
        EXPECT_EQ(grasps["run_id"], stages["run_id"]);
        ForceClosureParams fc;
        fc.half_angle_deg = grasps["parameters"]["half_angle_deg"].get<double>();
        double previous = 1e9;
        for (const auto& g : grasps["grasps"]) {
            std::array<Eigen::Vector3d, 4> x, n;
            for (int k = 0; k < 4; ++k)
                for (int a = 0; a < 3; ++a) {
                    x[k][a] = g["positions"][k][a].get<double>();
                    n[k][a] = g["normals"][k][a].get<double>();
                }
            EXPECT_TRUE(test_force_closure(x, n, WrenchFrame{}, fc).force_closure);
            EXPECT_LE(g["epsilon"].get<double>(), previous);
            previous = g["epsilon"].get<double>();
        }
        return grasps;
    }
    fs::path dir_;
    std::string last_line_;
};

constexpr const char* kSmall =
    " --set grasp.depth=2 --set grasp.output_grasps=20 --set grasp.samples_per_cell=4 -q";

TEST_F(RunTest, TorusSample) {
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + dir_.string() +
                  " --set source.count=300" + kSmall),
              0)
        << last_line_;
    EXPECT_EQ(check_outputs(dir_)["grasps"].size(), 20u);
}

TEST_F(RunTest, DuckSample) {
    ASSERT_EQ(run("run " + sample("duck.yaml") + " -o " + dir_.string() +
                  " --set source.count=300" + kSmall),
              0)
        << last_line_;
    EXPECT_EQ(check_outputs(dir_)["grasps"].size(), 20u);
}

TEST_F(RunTest, BunnyScansFusedAndOrientedByRayCasting) {
    ASSERT_EQ(run("run " + sample("bunny_scans.yaml") + " -o " + dir_.string() +
                  " --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    EXPECT_GT(check_outputs(dir_)["grasps"].size(), 0u);
}

TEST_F(RunTest, SingleKinectViewGivesNoGraspAndSaysWhy) {
    ASSERT_EQ(run("run " + sample("kinect_depth.yaml") + " -o " + dir_.string() +
                  " --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(dir_);
    EXPECT_TRUE(grasps["grasps"].empty());
    EXPECT_NE(grasps["reason"].get<std::string>().find("fuse more views"), std::string::npos);
}

TEST_F(RunTest, UntilStopsAfterTheStageAndDumpsStages) {
    ASSERT_EQ(run("run " + sample("kinect_depth.yaml") + " -o " + dir_.string() +
                  " --until voxel_downsample --dump-stages -q"),
              0)
        << last_line_;
    EXPECT_FALSE(fs::exists(dir_ / "grasps.json"));
    EXPECT_TRUE(fs::exists(dir_ / "stages" / "02_voxel_downsample.pcd"));
    EXPECT_EQ(read_json((dir_ / "stages.json").string())["stages"].size(), 3u);
}

struct BadConfig {
    std::string yaml, expected;
};
class RunBadConfig : public RunTest, public ::testing::WithParamInterface<BadConfig> {};

TEST_P(RunBadConfig, ExitsTwoNamingTheProblemWithNoOutputs) {
    const std::string config = write_config(GetParam().yaml);
    const fs::path out = dir_ / "out";
    EXPECT_EQ(run("run " + config + " -o " + out.string() + " -q"), 2);
    EXPECT_EQ(last_line_.rfind("fcgrasp: error: ", 0), 0u) << last_line_;
    EXPECT_NE(last_line_.find(GetParam().expected), std::string::npos) << last_line_;
    EXPECT_FALSE(fs::exists(out / "points.pcd"));
    EXPECT_FALSE(fs::exists(out / "grasps.json"));
}

const std::string kTorus = "source: {type: torus, count: 200}\n";
INSTANTIATE_TEST_SUITE_P(
    Config, RunBadConfig,
    ::testing::Values(
        BadConfig{kTorus + "stages: [ {voxel: {}} ]\n", "unknown stage; known stages: crop_box"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leafsize: 1}} ]\n",
                  "voxel_downsample: unknown key 'leafsize'; known keys: leaf_size"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leaf_size: abc}} ]\n",
                  "voxel_downsample.leaf_size: expected number"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leaf_size: -1}} ]\n", "voxel_downsample"},
        BadConfig{kTorus + "grasp: {half_angle_deg: 0}\n", "half_angle_deg"},
        BadConfig{kTorus + "grasp: {half_angle_deg: 90}\n", "half_angle_deg"},
        BadConfig{kTorus + "grasp: {depth: 0}\n", "depth"},
        BadConfig{kTorus + "grasp: {subdivision: 1}\n", "subdivision"},
        BadConfig{kTorus + "grasp: {halfangle: 10}\n", "grasp.halfangle: unknown key"},
        BadConfig{kTorus + "colour: red\n", "unknown top-level key 'colour'"},
        BadConfig{"source: {type: depth, depth: a.png}\n", "source.intrinsics"},
        BadConfig{"source: {type: pcd, path: missing.pcd}\n", "missing.pcd"},
        BadConfig{"source: {type: banana}\n", "source.type"},
        BadConfig{kTorus + "stages: [ {crop_box: {min: [5, 5, 5], max: [6, 6, 6]}} ]\n",
                  "crop_box"},
        BadConfig{kTorus + "stages: [ {orient_normals: {method: viewpoint}} ]\n", "orient_normals"},
        BadConfig{"source: {type: depth, depth: a.png, intrinsics: {fx: 0, fy: 1, cx: 1, cy: 1}}\n",
                  "intrinsics.fx"}));

}  // namespace
}  // namespace fcgrasp
