// Repeatability of build/bin/fcgrasp: the same input, config and seed give the same grasps.json
// (grasps and num_grasps, and every count) for 1, 2 and 8 search threads, on 1 or all CPUs for
// the stages' own parallelism, and on repeated runs. Only timings, the thread count and run_id
// may differ. Runs stopped by a time budget are exempt and must say so.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/grasp_json.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

struct CliRun {
    int code;
    std::string err;  ///< stderr
};

class RepeatabilityTest : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_repeat_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    /// Runs the binary (prefixed by `launcher`, e.g. "taskset -c 0"); keeps its stderr.
    CliRun run_cli(const std::string& args, const std::string& launcher = "") const {
        const std::string err = (dir_ / "stderr.txt").string();
        const std::string cmd =
            launcher + " " + std::string(FCGRASP_BINARY) + " " + args + " 2>" + err + " >/dev/null";
        const int status = std::system(cmd.c_str());
        std::ifstream in(err);
        std::stringstream text;
        text << in.rdbuf();
        return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    static std::string sample(const std::string& name) {
        return std::string(FCGRASP_SOURCE_DIR) + "/samples/" + name;
    }

    /// `fcgrasp run CONFIG ARGS -o DIR/NAME`; returns the output folder.
    fs::path run_config(const std::string& config, const std::string& args, const std::string& name,
                        const std::string& launcher = "") const {
        const fs::path out = dir_ / name;
        const CliRun r =
            run_cli("run " + sample(config) + " " + args + " -o " + out.string() + " -q", launcher);
        EXPECT_EQ(r.code, 0) << name << ": " << r.err;
        return out;
    }

    fs::path dir_;
};

std::string file_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// A PCD file without its "# fcgrasp run_id ..." comment line.
std::string pcd_without_run_id(const fs::path& p) {
    std::string text = file_text(p);
    const std::size_t at = text.find("# fcgrasp run_id ");
    if (at != std::string::npos) text.erase(at, text.find('\n', at) + 1 - at);
    return text;
}

/// grasps.json without what may change between runs: timings, the thread count and run_id.
nlohmann::json comparable(nlohmann::json doc) {
    doc.erase("run_id");
    if (doc.contains("provenance") && doc["provenance"].contains("resolved_config"))
        doc["provenance"]["resolved_config"]["grasp"].erase("threads");
    for (const char* k :
         {"first_grasp_s", "search_s", "verify_s", "rank_s", "refine_s", "total_s", "threads"})
        doc["stats"].erase(k);
    // A run stopped early counts the work every thread did, including cells other threads had
    // started past the stop: those counters depend on the scheduling (README, "Results follow
    // one canonical order"); the grasps do not.
    if (doc["stats"].contains("stopped_early") && !doc["stats"]["stopped_early"].is_null())
        for (const char* k : {"cells_searched", "cells_pruned", "raw_found", "cells_bounded",
                              "samples_bounded", "samples_capped"})
            doc["stats"].erase(k);
    return doc;
}

/// stages.json without timings and run_id.
nlohmann::json comparable_stages(nlohmann::json doc) {
    doc.erase("run_id");
    doc.erase("total_seconds");
    doc["source"].erase("seconds");
    for (auto& s : doc["stages"]) s.erase("seconds");
    return doc;
}

/// The grasps of `got` are those of `expected`, and so is every other field but timings.
void expect_same_document(const nlohmann::json& expected, const nlohmann::json& got,
                          const std::string& label) {
    ASSERT_EQ(got["grasps"].size(), expected["grasps"].size()) << label;
    EXPECT_EQ(got["stats"]["num_grasps"], expected["stats"]["num_grasps"]) << label;
    for (std::size_t i = 0; i < got["grasps"].size(); ++i)
        ASSERT_EQ(got["grasps"][i], expected["grasps"][i]) << label << ", grasp " << i;
    const nlohmann::json diff = nlohmann::json::diff(comparable(expected), comparable(got));
    EXPECT_TRUE(diff.empty()) << label << ": " << diff.dump();
}

/// The whole output folder of `fcgrasp run` matches the reference run's.
void expect_same_outputs(const fs::path& expected, const fs::path& got, const std::string& label) {
    expect_same_document(read_json((expected / "grasps.json").string()),
                         read_json((got / "grasps.json").string()), label);
    EXPECT_TRUE(pcd_without_run_id(expected / "points.pcd") ==
                pcd_without_run_id(got / "points.pcd"))
        << label;
    const nlohmann::json diff =
        nlohmann::json::diff(comparable_stages(read_json((expected / "stages.json").string())),
                             comparable_stages(read_json((got / "stages.json").string())));
    EXPECT_TRUE(diff.empty()) << label << ": " << diff.dump();
}

/// A reference document that makes the comparison meaningful: grasps found, the run complete.
void expect_complete_with_grasps(const nlohmann::json& doc) {
    EXPECT_GT(doc["grasps"].size(), 10u);
    EXPECT_GT(doc["stats"]["num_grasps"].get<std::uint64_t>(), doc["grasps"].size());
    EXPECT_TRUE(doc["stats"]["stopped_early"].is_null()) << doc["stats"];
}

TEST_F(RepeatabilityTest, TorusRunGivesTheSameGraspsForAnyThreadsAndOnRepeat) {
    const std::string args = "--set source.count=400 --set grasp.depth=3";
    const fs::path ref = run_config("torus.yaml", args + " --set grasp.threads=1", "t1");
    const auto doc = read_json((ref / "grasps.json").string());
    expect_complete_with_grasps(doc);
    EXPECT_EQ(doc["stats"]["num_points"], 400);
    for (const char* name : {"t2", "t8", "t8_again"}) {
        const std::string threads = name[1] == '2' ? "2" : "8";
        const fs::path out =
            run_config("torus.yaml", args + " --set grasp.threads=" + threads, name);
        expect_same_outputs(ref, out, name);
    }
}

TEST_F(RepeatabilityTest, GraspCommandGivesTheSameGraspsForAnyThreadsAndOnRepeat) {
    ASSERT_EQ(run_cli("sample torus -o " + path("torus.pcd") + " --count 400 --seed 3").code, 0);
    const auto grasp = [&](const std::string& threads, const std::string& name) {
        const CliRun r = run_cli("grasp " + path("torus.pcd") + " -o " + path(name) +
                                 " --depth 3 --output-grasps 200 -q --threads " + threads);
        EXPECT_EQ(r.code, 0) << r.err;
        return read_json(path(name));
    };
    const auto ref = grasp("1", "g1.json");
    expect_complete_with_grasps(ref);
    expect_same_document(ref, grasp("2", "g2.json"), "threads 2");
    expect_same_document(ref, grasp("8", "g8.json"), "threads 8");
    expect_same_document(ref, grasp("8", "g8_again.json"), "threads 8, again");
    expect_same_document(ref, grasp("0", "g0.json"), "threads 0 (all)");
}

TEST_F(RepeatabilityTest, DuckMeshRunIsRepeatableOnOneOrAllCpus) {
    const std::string args = "--set source.count=400 --set grasp.depth=3";
    const fs::path ref =
        run_config("duck.yaml", args + " --set grasp.threads=1", "one_cpu", "taskset -c 0");
    expect_complete_with_grasps(read_json((ref / "grasps.json").string()));
    expect_same_outputs(ref, run_config("duck.yaml", args + " --set grasp.threads=2", "t2"), "t2");
    expect_same_outputs(ref, run_config("duck.yaml", args + " --set grasp.threads=8", "t8"), "t8");
    expect_same_outputs(ref, run_config("duck.yaml", args + " --set grasp.threads=8", "t8_again"),
                        "t8 again");
}

TEST_F(RepeatabilityTest, BunnyRaycastRandomSamplingRunIsRepeatableOnOneOrAllCpus) {
    // Estimate_normals, orient_normals (raycast) and the outlier filter run in parallel over all
    // CPUs; taskset -c 0 runs them on one.
    const std::string args = "--set stages.sample.count=300 --set grasp.depth=3";
    const fs::path ref =
        run_config("bunny_scans.yaml", args + " --set grasp.threads=1", "one_cpu", "taskset -c 0");
    expect_complete_with_grasps(read_json((ref / "grasps.json").string()));
    expect_same_outputs(ref, run_config("bunny_scans.yaml", args + " --set grasp.threads=2", "t2"),
                        "t2");
    expect_same_outputs(ref, run_config("bunny_scans.yaml", args + " --set grasp.threads=8", "t8"),
                        "t8");
}

TEST_F(RepeatabilityTest, GraspLimitStopIsRepeatableAndSaysWhy) {
    const std::string args =
        "--set source.count=400 --set grasp.depth=3 --set grasp.max_grasps_in_memory=3000 "
        "--set grasp.stream=false";
    const fs::path ref = run_config("torus.yaml", args + " --set grasp.threads=1", "t1");
    const auto doc = read_json((ref / "grasps.json").string());
    EXPECT_EQ(doc["stats"]["stopped_early"], "grasp_limit");
    EXPECT_EQ(doc["stats"]["num_grasps"], 3000);
    for (const char* threads : {"2", "8"})
        expect_same_outputs(
            ref, run_config("torus.yaml", args + " --set grasp.threads=" + threads, threads),
            std::string("threads ") + threads);

    ASSERT_EQ(run_cli("sample torus -o " + path("torus.pcd") + " --count 400").code, 0);
    const CliRun r = run_cli("grasp " + path("torus.pcd") + " -o " + path("g.json") +
                             " --depth 3 --max-grasps-in-memory 3000 --no-stream");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("stopped early: grasp_limit"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--max-grasps-in-memory"), std::string::npos) << r.err;
    EXPECT_EQ(read_json(path("g.json"))["stats"]["stopped_early"], "grasp_limit");
}

TEST_F(RepeatabilityTest, TimeBudgetStopIsExemptAndSaysSo) {
    // A 1200-point torus at D = 4 takes tens of seconds: 0.3 s stops it in the middle.
    ASSERT_EQ(run_cli("sample torus -o " + path("torus.pcd") + " --count 1200").code, 0);
    const CliRun r = run_cli("grasp " + path("torus.pcd") + " -o " + path("g.json") +
                             " --time-budget-s 0.3 --output-grasps 20");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("stopped early: time_budget"), std::string::npos) << r.err;
    const auto doc = read_json(path("g.json"));
    EXPECT_EQ(doc["stats"]["stopped_early"], "time_budget");
    EXPECT_LT(doc["stats"]["cells_completed"].get<std::uint64_t>(),
              doc["stats"]["top_level_cells"].get<std::uint64_t>());

    const fs::path out = run_config(
        "torus.yaml", "--set grasp.time_budget_s=0.3 --set grasp.output_grasps=20", "run");
    EXPECT_EQ(read_json((out / "grasps.json").string())["stats"]["stopped_early"], "time_budget");
}

}  // namespace
}  // namespace fcgrasp
