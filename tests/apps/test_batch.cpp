// End-to-end tests of `fcgrasp batch` over tiny tori: a bad manifest exits 2 in one line, a rerun
// skips every complete item, a removed or corrupted item alone runs again, a bad item is recorded
// and exits 4, SIGTERM half way leaves only complete items and the rerun finishes without
// running any twice, and shards merged equal one unsharded run.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/common/batch_items.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using test::file_text;
using test::result_fields;
using test::summary_items;

class BatchTest : public ::testing::Test {
  protected:
    void SetUp() override {
        const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_batch_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        out_ = dir_ / "out";
    }
    void TearDown() override { fs::remove_all(dir_); }

    int batch(const std::string& args) { return test::run_fcgrasp("batch " + args, err()); }
    fs::path err() const { return dir_ / "stderr.txt"; }
    std::string last_line() const {
        std::ifstream in(err());
        std::string last;
        for (std::string line; std::getline(in, line);)
            if (!line.empty()) last = line;
        return last;
    }
    std::map<std::string, std::string> run_ids() const {
        std::map<std::string, std::string> ids;
        for (const auto& [name, it] : summary_items(out_ / "summary.json"))
            ids[name] = it["run_id"].get<std::string>();
        return ids;
    }

    fs::path dir_, out_;
};

TEST_F(BatchTest, BadManifestExits2WithOneLineNamingFileAndLine) {
    const std::string manifest = (dir_ / "m.txt").string();
    std::ofstream(manifest) << "# tori\nitems/*.yaml\n";
    EXPECT_EQ(batch(manifest + " -o " + out_.string()), 2);
    EXPECT_EQ(last_line(), "fcgrasp: error: " + manifest +
                               ":2: the glob 'items/*.yaml' matches "
                               "no file (relative to " +
                               dir_.string() + ")");
    EXPECT_EQ(file_text(err()).find('\n'), file_text(err()).size() - 1);
    EXPECT_FALSE(fs::exists(out_));
    EXPECT_EQ(batch(manifest), 2);
    EXPECT_EQ(last_line(), "fcgrasp: error: batch: give the batch's folder with -o DIR");
    EXPECT_EQ(batch(manifest + " -o " + out_.string() + " --shard 4/4"), 2);
    EXPECT_EQ(last_line(),
              "fcgrasp: error: --shard: '4/4' must be I/N with N >= 1 and I from 0 "
              "to N-1, e.g. 0/4");
}

TEST_F(BatchTest, RerunSkipsCompleteItemsAndRedoesOnlyABrokenOne) {
    const std::string manifest = test::write_torus_manifest(dir_, 4);
    ASSERT_EQ(batch(manifest + " -o " + out_.string()), 0) << file_text(err());
    const auto first = summary_items(out_ / "summary.json");
    ASSERT_EQ(first.size(), 4u);
    for (const auto& [name, it] : first) {
        EXPECT_EQ(it["status"], "complete") << name;
        EXPECT_EQ(it["ran"], true) << name;
        EXPECT_EQ(it["points"], 300) << name;
        EXPECT_GT(it["grasps_found"].get<int>(), 0) << name;
        EXPECT_EQ(it["grasps_written"], 20) << name;
        EXPECT_GT(it["best_epsilon"].get<double>(), 0.0) << name;
        for (const char* f : {"grasps.json", "grasps.ply", "report.png", "points.pcd",
                              "config.resolved.yaml", "stages.json"})
            EXPECT_TRUE(fs::exists(out_ / name / f)) << name << "/" << f;
    }
    const auto ids = run_ids();

    // Again: nothing runs, every result stays.
    ASSERT_EQ(batch(manifest + " -o " + out_.string()), 0) << file_text(err());
    for (const auto& [name, it] : summary_items(out_ / "summary.json")) {
        EXPECT_EQ(it["ran"], false) << name;
        EXPECT_EQ(result_fields(it), result_fields(first.at(name))) << name;
    }
    EXPECT_EQ(run_ids(), ids);

    // One folder removed, one grasps.json cut in half: those two run, the others do not.
    fs::remove_all(out_ / "torus_1");
    const std::string g = file_text(out_ / "torus_2" / "grasps.json");
    std::ofstream(out_ / "torus_2" / "grasps.json") << g.substr(0, g.size() / 2);
    ASSERT_EQ(batch(manifest + " -o " + out_.string()), 0) << file_text(err());
    const auto third = summary_items(out_ / "summary.json");
    const auto now = run_ids();
    for (const auto& [name, it] : third) {
        const bool redone = name == "torus_1" || name == "torus_2";
        EXPECT_EQ(it["ran"], redone) << name;
        EXPECT_EQ(now.at(name) != ids.at(name), redone) << name;
        EXPECT_EQ(result_fields(it), result_fields(first.at(name))) << name;
    }

    // An input's change reruns its item: the resolved config differs.
    std::ofstream(dir_ / "items" / "torus_3.yaml", std::ios::app) << "output: { dir: elsewhere }\n";
    ASSERT_EQ(batch(manifest + " -o " + out_.string()), 0);
    for (const auto& [name, it] : summary_items(out_ / "summary.json"))
        EXPECT_EQ(it["ran"], name == "torus_3") << name;  // the config's hash changed
}

TEST_F(BatchTest, ABadItemIsRecordedAndTheBatchExits4) {
    test::write_torus_manifest(dir_, 2);
    std::ofstream(dir_ / "bad.yaml")
        << "source: { type: torus, count: 300 }\ngrasp: { depth: 99 }\n";
    const std::string manifest = (dir_ / "m.yaml").string();
    std::ofstream(manifest) << "- items/torus_0.yaml\n- missing.pcd\n- bad.yaml\n"
                               "- {path: items/torus_1.yaml, set: {grasp.half_angle_deg: 95}}\n";
    EXPECT_EQ(batch(manifest + " -o " + out_.string()), 4);
    const auto items = summary_items(out_ / "summary.json");
    ASSERT_EQ(items.size(), 4u);
    EXPECT_EQ(items.at("torus_0")["status"], "complete");
    EXPECT_EQ(items.at("missing")["status"], "failed");
    EXPECT_EQ(items.at("missing")["exit_code"], 2);
    EXPECT_EQ(items.at("missing")["reason"], (dir_ / "missing.pcd").string() + ": no such file");
    EXPECT_EQ(items.at("bad")["exit_code"], 2);
    EXPECT_NE(items.at("bad")["reason"].get<std::string>().find("depth"), std::string::npos);
    EXPECT_EQ(items.at("torus_1")["exit_code"], 2);
    EXPECT_NE(items.at("torus_1")["reason"].get<std::string>().find("half_angle_deg"),
              std::string::npos);
    EXPECT_FALSE(fs::exists(out_ / "missing"));
    const std::string csv = file_text(out_ / "summary.csv");
    EXPECT_EQ(csv.rfind("index,item,name,status,ran,exit_code,points,grasps_found,", 0), 0u);
    EXPECT_NE(csv.find("1,missing.pcd,missing,failed,yes,2,"), std::string::npos) << csv;
}

TEST_F(BatchTest, SigtermHalfWayLeavesOnlyCompleteItemsAndTheRerunRunsNoneTwice) {
    const std::string manifest = test::write_torus_manifest(dir_, 8);
    std::vector<std::string> args = {FCGRASP_BINARY, "batch", manifest, "-o", out_.string()};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const int fd = ::open(err().c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 2);
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    // Half way: after the third of eight items.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (file_text(err()).find("[3/8]") == std::string::npos &&
           std::chrono::steady_clock::now() < give_up)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_EQ(::kill(pid, SIGTERM), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 143) << file_text(err());
    EXPECT_NE(last_line().find("fcgrasp: error: interrupted: stopped by SIGTERM"),
              std::string::npos)
        << last_line();

    // Only complete folders: no private folder of a stopped run, no item folder without its set.
    const auto stopped = summary_items(out_ / "summary.json");
    std::map<std::string, std::string> done_ids;
    for (const auto& [name, it] : stopped) {
        if (it["status"] == "complete") {
            done_ids[name] = it["run_id"].get<std::string>();
        } else {
            EXPECT_TRUE(it["status"] == "interrupted" || it["status"] == "pending") << name;
            EXPECT_FALSE(fs::exists(out_ / name)) << name;
        }
    }
    EXPECT_GE(done_ids.size(), 3u);
    EXPECT_LT(done_ids.size(), 8u);
    for (const auto& e : fs::directory_iterator(out_))
        EXPECT_NE(e.path().filename().string().rfind(".fcgrasp-tmp-", 0), 0u) << e.path();

    ASSERT_EQ(batch(manifest + " -o " + out_.string()), 0) << file_text(err());
    const auto resumed = summary_items(out_ / "summary.json");
    ASSERT_EQ(resumed.size(), 8u);
    for (const auto& [name, it] : resumed) {
        EXPECT_EQ(it["status"], "complete") << name;
        const bool was_done = done_ids.count(name) > 0;
        EXPECT_EQ(it["ran"], !was_done) << name;
        if (was_done) {
            EXPECT_EQ(it["run_id"], done_ids.at(name)) << name;
        }
    }
}

TEST_F(BatchTest, ShardsMergedEqualOneRunAndJobsChangeNoResult) {
    const std::string manifest = test::write_torus_manifest(dir_, 6);
    const fs::path local = dir_ / "local";
    ASSERT_EQ(test::run_fcgrasp("batch " + manifest + " -o " + local.string() + " --jobs 1", err()),
              0);
    ASSERT_EQ(batch(manifest + " -o " + out_.string() + " --jobs 2"), 0) << file_text(err());
    const auto one = summary_items(local / "summary.json");
    const auto two = summary_items(out_ / "summary.json");
    ASSERT_EQ(one.size(), 6u);
    for (const auto& [name, it] : one) EXPECT_EQ(result_fields(two.at(name)), result_fields(it));

    const fs::path sharded = dir_ / "sharded";
    for (int i = 0; i < 3; ++i)
        ASSERT_EQ(test::run_fcgrasp("batch " + manifest + " -o " + sharded.string() + " --shard " +
                                        std::to_string(i) + "/3",
                                    err()),
                  0)
            << file_text(err());
    for (int i = 0; i < 3; ++i)
        EXPECT_TRUE(fs::exists(sharded / ("summary-" + std::to_string(i) + "-of-3.csv")));
    ASSERT_EQ(test::run_fcgrasp("batch --merge " + sharded.string(), err()), 0) << file_text(err());
    const auto merged = summary_items(sharded / "summary.json");
    ASSERT_EQ(merged.size(), one.size());
    for (const auto& [name, it] : one) EXPECT_EQ(result_fields(merged.at(name)), result_fields(it));

    // A missing shard: the merge still writes what it has and exits 4.
    fs::remove(sharded / "summary-1-of-3.json");
    EXPECT_EQ(test::run_fcgrasp("batch --merge " + sharded.string(), err()), 4);
    EXPECT_NE(file_text(err()).find("no summary of shard(s) 1"), std::string::npos);
}

}  // namespace
}  // namespace fcgrasp
