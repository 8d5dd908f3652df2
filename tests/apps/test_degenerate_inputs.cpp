// Valid but degenerate inputs of tests/bad_inputs/degenerate_*: not errors. Each exits 0, writes
// an empty grasp list with a reason, and reports how many points it dropped.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/grasp_json.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(FCGRASP_SOURCE_DIR) / "tests" / "bad_inputs";

class DegenerateInput : public ::testing::Test {
  protected:
    void SetUp() override {
        const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_degenerate_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    /// Runs the binary with stderr kept in err_; returns the exit code.
    int run(const std::string& args) {
        const fs::path err = dir_ / "stderr.txt";
        const int status = std::system(
            (std::string(FCGRASP_BINARY) + " " + args + " 2>" + err.string() + " >/dev/null")
                .c_str());
        std::ifstream in(err);
        std::stringstream text;
        text << in.rdbuf();
        err_ = text.str();
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::string corpus(const std::string& name) const { return (kCorpus / name).string(); }

    /// `fcgrasp grasp` on a corpus file; returns grasps.json.
    nlohmann::json grasp(const std::string& name) {
        const fs::path out = dir_ / "g.json";
        EXPECT_EQ(run("grasp " + corpus(name) + " -o " + out.string() + " --depth 2"), 0) << err_;
        return fs::exists(out) ? read_json(out.string()) : nlohmann::json();
    }
    /// `fcgrasp run` on a corpus config; returns grasps.json and keeps stages.json in stages_.
    nlohmann::json run_config(const std::string& name) {
        const fs::path out = dir_ / "run";
        EXPECT_EQ(run("run " + corpus(name) + " -o " + out.string() +
                      " --set grasp.depth=2 --set grasp.samples_per_cell=4 -q"),
                  0)
            << err_;
        if (!fs::exists(out / "grasps.json") || !fs::exists(out / "stages.json")) {
            ADD_FAILURE() << "no grasps.json / stages.json in " << out;
            return nlohmann::json();
        }
        stages_ = read_json((out / "stages.json").string());
        return read_json((out / "grasps.json").string());
    }
    static std::string reason_of(const nlohmann::json& doc) {
        return doc.is_object() && doc.contains("reason") && doc["reason"].is_string()
                   ? doc["reason"].get<std::string>()
                   : "";
    }
    static void expect_empty_with_reason(const nlohmann::json& doc) {
        ASSERT_TRUE(doc.is_object()) << doc;
        ASSERT_TRUE(doc.contains("grasps")) << doc;
        EXPECT_TRUE(doc["grasps"].empty()) << doc["grasps"].size() << " grasps";
        ASSERT_TRUE(doc.contains("reason") && doc["reason"].is_string()) << doc;
        EXPECT_FALSE(doc["reason"].get<std::string>().empty());
    }

    fs::path dir_;
    std::string err_;
    nlohmann::json stages_;
};

TEST_F(DegenerateInput, PointsOnOnePlaneGiveNoGraspAndAReason) {
    const nlohmann::json doc = grasp("degenerate_plane.pcd");
    expect_empty_with_reason(doc);
    // The grasp command reads strictly: nothing is dropped, every point reaches the search.
    EXPECT_EQ(doc["stats"]["num_points"], 25) << doc["stats"];
    EXPECT_NE(err_.find("25 points"), std::string::npos) << err_;
}

TEST_F(DegenerateInput, PointsOnOneLineGiveNoGraspAndAReason) {
    const nlohmann::json doc = grasp("degenerate_line.pcd");
    expect_empty_with_reason(doc);
    EXPECT_EQ(doc["stats"]["num_points"], 20) << doc["stats"];
    EXPECT_NE(err_.find("20 points"), std::string::npos) << err_;
}

TEST_F(DegenerateInput, AllZeroDepthImageGivesNoPointsAndAReason) {
    const nlohmann::json doc = run_config("degenerate_zero_depth.yaml");
    expect_empty_with_reason(doc);
    EXPECT_NE(reason_of(doc).find("no valid points"), std::string::npos) << doc;
    // The source drops a depth image's invalid pixels and counts them as holes.
    EXPECT_EQ(stages_["source"]["holes"], 12) << stages_;
    EXPECT_EQ(stages_["source"]["points"], 0) << stages_;
}

TEST_F(DegenerateInput, MeshOfZeroAreaFacesGivesNoPointsAndAReason) {
    const nlohmann::json doc = run_config("degenerate_zero_area.yaml");
    expect_empty_with_reason(doc);
    EXPECT_NE(reason_of(doc).find("have zero area"), std::string::npos) << doc;
    EXPECT_EQ(stages_["source"]["points"], 0) << stages_;
    EXPECT_EQ(stages_["source"]["dropped_non_finite"], 0) << stages_;
}

TEST_F(DegenerateInput, NanPointsAmongGoodOnesAreDroppedAndCounted) {
    const nlohmann::json doc = run_config("degenerate_nan_points.yaml");
    // A cap seen from one side: its inward normals lie in a half-space, so no grasp.
    expect_empty_with_reason(doc);
    EXPECT_NE(reason_of(doc).find("half-space"), std::string::npos) << doc;
    EXPECT_EQ(stages_["source"]["dropped_non_finite"], 3) << stages_;
    EXPECT_EQ(stages_["source"]["points"], 37) << stages_;
}

}  // namespace
}  // namespace fcgrasp
