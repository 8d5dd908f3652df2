// `fcgrasp render GRASPS.json -o FIG.png`: the picture of a run's output, and its bad inputs.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "pipeline/sources/torus.hpp"
#include "report/report.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class RenderCli : public ::testing::Test {
  protected:
    /// One small torus run for all tests: DIR/grasps.json and DIR/points.pcd.
    static void SetUpTestSuite() {
        run_dir_ =
            fs::path(::testing::TempDir()) / ("fcgrasp_render_run_" + std::to_string(::getpid()));
        fs::remove_all(run_dir_);
        const std::string cmd = std::string(FCGRASP_BINARY) + " run " + FCGRASP_SOURCE_DIR +
                                "/samples/torus.yaml -o " + run_dir_.string() +
                                " --set source.count=300 --set grasp.depth=2"
                                " --set grasp.output_grasps=20 -q >/dev/null 2>&1";
        run_status_ = std::system(cmd.c_str());
    }
    static void TearDownTestSuite() { fs::remove_all(run_dir_); }

    void SetUp() override {
        ASSERT_EQ(run_status_, 0) << "fcgrasp run on samples/torus.yaml failed";
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_render_" + name + "_" + std::to_string(::getpid()));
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
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    static std::string grasps() { return (run_dir_ / "grasps.json").string(); }
    /// Whether the test folder holds no temporary of the atomic writer (NAME.tmp-PID).
    bool no_temporaries() const {
        for (const auto& e : fs::directory_iterator(dir_))
            if (e.path().filename().string().find(".tmp") != std::string::npos) return false;
        return true;
    }

    /// The command fails with exit 2, an error line naming `subject`, and writes no picture.
    void expect_rejected(const std::string& args, const std::string& subject) {
        const std::string out = path("fig.png");
        EXPECT_EQ(run("render " + args + " -o " + out), 2) << last_line_;
        EXPECT_EQ(last_line_.rfind("fcgrasp: error: " + subject + ": ", 0), 0u) << last_line_;
        EXPECT_FALSE(fs::exists(out));
        EXPECT_TRUE(no_temporaries());
    }

    static inline fs::path run_dir_;
    static inline int run_status_ = -1;
    fs::path dir_;
    std::string last_line_;
};

TEST_F(RenderCli, DrawsTheRunsGraspsAndPly) {
    ASSERT_EQ(run("render " + grasps() + " -o " + path("fig.png") + " --ply " + path("g.ply")), 0)
        << last_line_;
    const cv::Mat image = cv::imread(path("fig.png"), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty());
    EXPECT_EQ(image.cols, kReportWidth);
    EXPECT_EQ(image.rows, kReportHeight);
    EXPECT_TRUE(no_temporaries());
    std::ifstream ply(path("g.ply"));
    std::string first;
    std::getline(ply, first);
    EXPECT_EQ(first, "ply");
    EXPECT_NE(last_line_.find("20 grasps on 300 points"), std::string::npos) << last_line_;
}

TEST_F(RenderCli, PointsCanBeGivenExplicitly) {
    fs::copy_file(grasps(), path("grasps.json"));
    ASSERT_EQ(run("render " + path("grasps.json") + " --points " +
                  (run_dir_ / "points.pcd").string() + " -o " + path("fig.png") + " -q"),
              0)
        << last_line_;
    EXPECT_FALSE(cv::imread(path("fig.png")).empty());
}

TEST_F(RenderCli, MissingGraspsFile) {
    expect_rejected(path("nothing.json"), path("nothing.json"));
}

TEST_F(RenderCli, NotJson) {
    std::ofstream(path("grasps.json")) << "not json {";
    fs::copy_file(run_dir_ / "points.pcd", path("points.pcd"));
    expect_rejected(path("grasps.json"), path("grasps.json"));
}

TEST_F(RenderCli, NotAGraspsDocument) {
    std::ofstream(path("grasps.json")) << R"({"run_id": "x", "stages": []})";
    fs::copy_file(run_dir_ / "points.pcd", path("points.pcd"));
    expect_rejected(path("grasps.json"), path("grasps.json"));
    EXPECT_NE(last_line_.find("not a fcgrasp.grasps/1 document"), std::string::npos);
}

TEST_F(RenderCli, MalformedGrasp) {
    nlohmann::json doc = read_json(grasps());
    doc["grasps"][3]["positions"][1] = "here";
    std::ofstream(path("grasps.json")) << doc.dump();
    fs::copy_file(run_dir_ / "points.pcd", path("points.pcd"));
    expect_rejected(path("grasps.json"), path("grasps.json"));
    EXPECT_NE(last_line_.find("grasp 3:"), std::string::npos) << last_line_;
}

TEST_F(RenderCli, PointsMissingBesideTheGrasps) {
    fs::copy_file(grasps(), path("grasps.json"));
    expect_rejected(path("grasps.json"), path("points.pcd"));
}

TEST_F(RenderCli, TooFewPoints) {
    fs::copy_file(grasps(), path("grasps.json"));
    TorusParams tp;
    tp.count = 10;
    write_surface_points_pcd(path("points.pcd"), sample_torus(tp));
    expect_rejected(path("grasps.json"), path("points.pcd"));
    EXPECT_NE(last_line_.find("has 10 points but grasp"), std::string::npos) << last_line_;
}

TEST_F(RenderCli, OtherPoints) {
    // As many points as the run's, but another sample: the contacts do not match.
    TorusParams tp;
    tp.count = 300;
    tp.seed = 99;
    write_surface_points_pcd(path("other.pcd"), sample_torus(tp));
    expect_rejected(grasps() + " --points " + path("other.pcd"), path("other.pcd"));
    EXPECT_NE(last_line_.find("use the points the grasps were planned on"), std::string::npos)
        << last_line_;
}

TEST_F(RenderCli, OutputMustBePng) {
    EXPECT_EQ(run("render " + grasps() + " -o " + path("fig.jpg")), 2);
    EXPECT_EQ(last_line_.rfind("fcgrasp: error: --output: ", 0), 0u) << last_line_;
    EXPECT_FALSE(fs::exists(path("fig.jpg")));
}

TEST_F(RenderCli, UnwritableOutput) {
    const std::string out = path("no_folder/fig.png");
    EXPECT_EQ(run("render " + grasps() + " -o " + out), 2);
    EXPECT_EQ(last_line_.rfind("fcgrasp: error: " + out + ": ", 0), 0u) << last_line_;
}

}  // namespace
}  // namespace fcgrasp
