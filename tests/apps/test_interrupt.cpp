// Ctrl-C during a long run of build/bin/fcgrasp: SIGINT in the middle of the search stops the
// process with exit code 130 and leaves no output, finished or half-written.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// The requirement is 1 s; the assertion allows twice that so that a loaded machine cannot fail a
/// correct program, and the measured latency is printed.
constexpr double kMaxLatencyS = 2.0;

std::string file_text(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

class InterruptTest : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_interrupt_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        if (pid_ > 0) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
        fs::remove_all(dir_);
    }

    /// Starts the binary with `args`, stderr to DIR/stderr.txt, stdout discarded.
    void start(const std::vector<std::string>& args) {
        const std::string err = (dir_ / "stderr.txt").string();
        std::vector<std::string> argv_s{FCGRASP_BINARY};
        argv_s.insert(argv_s.end(), args.begin(), args.end());
        std::vector<char*> argv;
        for (std::string& a : argv_s) argv.push_back(a.data());
        argv.push_back(nullptr);
        pid_ = ::fork();
        ASSERT_GE(pid_, 0);
        if (pid_ == 0) {
            const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const int null = ::open("/dev/null", O_WRONLY);
            ::dup2(fd, 2);
            ::dup2(null, 1);
            ::execv(argv[0], argv.data());
            ::_exit(127);
        }
    }
    std::string err() const { return file_text(dir_ / "stderr.txt"); }

    /// Waits (at most `timeout_s`) until stderr contains `text`; false if the process ended first.
    bool wait_for_stderr(const std::string& text, double timeout_s) {
        const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
        while (Clock::now() < until) {
            if (err().find(text) != std::string::npos) return true;
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                pid_ = -1;
                return false;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        return false;
    }

    /// Sends SIGINT, waits up to kMaxLatencyS for the exit; returns the exit code (-1 if it did
    /// not exit normally, -2 if it still runs) and sets latency_s_.
    int interrupt() {
        const auto sent = Clock::now();
        EXPECT_EQ(::kill(pid_, SIGINT), 0);
        while (std::chrono::duration<double>(Clock::now() - sent).count() < kMaxLatencyS) {
            int status = 0;
            if (::waitpid(pid_, &status, WNOHANG) == pid_) {
                latency_s_ = std::chrono::duration<double>(Clock::now() - sent).count();
                pid_ = -1;
                return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        return -2;
    }

    /// Names in `folder` that are outputs or leftovers (anything but stderr.txt and inputs).
    std::vector<std::string> entries(const fs::path& folder) const {
        std::vector<std::string> names;
        if (!fs::exists(folder)) return names;
        for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename());
        return names;
    }

    fs::path dir_;
    pid_t pid_ = -1;
    double latency_s_ = -1.0;
};

TEST_F(InterruptTest, CtrlCDuringTheSearchOfRunExits130AndWritesNothing) {
    // 2000 torus points at D = 4: minutes of search.
    const fs::path out = dir_ / "out";
    start({"run", std::string(FCGRASP_SOURCE_DIR) + "/samples/torus.yaml", "--set",
           "source.count=2000", "--set", "grasp.depth=4", "-o", out.string()});
    ASSERT_TRUE(wait_for_stderr("grasp: searching", 60.0)) << err();
    // Well inside the search: grasps found, cells being worked on by every thread.
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const int code = interrupt();
    ASSERT_NE(code, -2) << "still running " << kMaxLatencyS << " s after SIGINT; stderr:\n"
                        << err();
    std::cout << "fcgrasp run: exit " << code << " " << latency_s_ << " s after SIGINT\n";
    EXPECT_EQ(code, 130) << err();
    EXPECT_NE(err().find("interrupted"), std::string::npos) << err();
    // Nothing written, no temporary folder left behind.
    EXPECT_TRUE(entries(out).empty()) << "left in the output folder: " << entries(out).front();
}

TEST_F(InterruptTest, CtrlCDuringGraspExits130AndWritesNothing) {
    const fs::path pcd = dir_ / "torus.pcd";
    ASSERT_EQ(std::system((std::string(FCGRASP_BINARY) + " sample torus -o " + pcd.string() +
                           " --count 2000 2>/dev/null")
                              .c_str()),
              0);
    const fs::path out = dir_ / "out";
    fs::create_directories(out);
    start({"grasp", pcd.string(), "-o", (out / "g.json").string()});
    // Reading 2000 points takes milliseconds; the search then runs for minutes.
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const int code = interrupt();
    ASSERT_NE(code, -2) << "still running " << kMaxLatencyS << " s after SIGINT; stderr:\n"
                        << err();
    std::cout << "fcgrasp grasp: exit " << code << " " << latency_s_ << " s after SIGINT\n";
    EXPECT_EQ(code, 130) << err();
    EXPECT_NE(err().find("interrupted"), std::string::npos) << err();
    EXPECT_TRUE(entries(out).empty()) << "left in the output folder: " << entries(out).front();
}

TEST_F(InterruptTest, OldOutputsSurviveAnInterruptedRun) {
    // A finished small run first, then an interrupted long one into the same folder: the old set
    // stays, whole.
    const fs::path out = dir_ / "out";
    const std::string torus = std::string(FCGRASP_SOURCE_DIR) + "/samples/torus.yaml";
    ASSERT_EQ(std::system((std::string(FCGRASP_BINARY) + " run " + torus +
                           " --set source.count=300 --set grasp.depth=2 -q -o " + out.string())
                              .c_str()),
              0);
    const std::string before = file_text(out / "grasps.json");
    ASSERT_FALSE(before.empty());
    start({"run", torus, "--set", "source.count=2000", "-o", out.string()});
    ASSERT_TRUE(wait_for_stderr("grasp: searching", 60.0)) << err();
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const int code = interrupt();
    ASSERT_NE(code, -2) << err();
    EXPECT_EQ(code, 130) << err();
    EXPECT_EQ(file_text(out / "grasps.json"), before);
    for (const std::string& name : entries(out)) EXPECT_NE(name.rfind(".tmp-", 0), 0u) << name;
}

}  // namespace
}  // namespace fcgrasp
