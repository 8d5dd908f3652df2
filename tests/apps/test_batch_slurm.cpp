// `fcgrasp batch --slurm-script` on a real single-node Slurm (Debian's slurm-wlm): slurmctld and
// slurmd started by hand from a config in a temporary folder (no munge: auth/none, cred/none),
// a 4-task job array over a small manifest and the merge job after it; the merged summary must
// equal a local `--jobs 1` run item for item, times aside. Without the Slurm binaries the test
// fails as root or in CI (CI=true) and is skipped only on a developer's machine.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/common/batch_items.hpp"

extern char** environ;

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test::file_text;
using test::result_fields;
using test::summary_items;

/// The path of `name` in PATH, /usr/sbin or /usr/bin; "" when absent.
std::string find_program(const std::string& name) {
    std::string dirs = std::getenv("PATH") ? std::getenv("PATH") : "";
    dirs += ":/usr/sbin:/usr/bin:/usr/local/sbin:/usr/local/bin";
    std::size_t start = 0;
    while (start <= dirs.size()) {
        const std::size_t end = std::min(dirs.find(':', start), dirs.size());
        const fs::path p = fs::path(dirs.substr(start, end - start)) / name;
        if (end > start && ::access(p.c_str(), X_OK) == 0) return p.string();
        start = end + 1;
    }
    return "";
}

/// The output of a shell command (its stdout).
std::string capture(const std::string& command) {
    std::string out;
    if (FILE* p = ::popen(command.c_str(), "r")) {
        char buf[256];
        while (std::fgets(buf, sizeof(buf), p)) out += buf;
        ::pclose(p);
    }
    return out;
}

class BatchSlurmTest : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::path(::testing::TempDir()) / ("fcgrasp_slurm_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "state");
        fs::create_directories(dir_ / "spool");
    }
    void TearDown() override {
        if (!daemons_.empty()) capture("scancel --quiet --user=" + user() + " 2>/dev/null");
        // The daemons by their process ids, never by name: another Slurm may run here.
        for (const pid_t pid : daemons_) ::kill(pid, SIGTERM);
        for (const pid_t pid : daemons_) {
            const auto until = Clock::now() + std::chrono::seconds(10);
            int status = 0;
            while (::waitpid(pid, &status, WNOHANG) == 0 && Clock::now() < until)
                std::this_thread::sleep_for(std::chrono::milliseconds(20));
            if (::waitpid(pid, &status, WNOHANG) == 0) {
                ::kill(pid, SIGKILL);
                ::waitpid(pid, &status, 0);
            }
        }
        ::unsetenv("SLURM_CONF");
        fs::remove_all(dir_);
    }

    static std::string user() {
        const passwd* pw = ::getpwuid(::geteuid());
        return pw ? pw->pw_name : "root";
    }

    /// The config of a one-node cluster on this host, with ports of this process's own.
    void write_config() {
        char host[256] = {};
        ::gethostname(host, sizeof(host) - 1);
        std::string h = host;
        h = h.substr(0, h.find('.'));
        const int port = 20000 + static_cast<int>(::getpid() % 20000) * 2;
        const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
        const std::string d = dir_.string();
        std::ofstream(dir_ / "slurm.conf")
            << "ClusterName=fcgrasptest\nSlurmctldHost=" << h << "\nAuthType=auth/none\n"
            << "CredType=cred/none\nSlurmUser=" << user() << "\nSlurmctldPort=" << port
            << "\nSlurmdPort=" << port + 1 << "\nStateSaveLocation=" << d << "/state\n"
            << "SlurmdSpoolDir=" << d << "/spool\nSlurmctldPidFile=" << d << "/slurmctld.pid\n"
            << "SlurmdPidFile=" << d << "/slurmd.pid\nSlurmctldLogFile=" << d
            << "/slurmctld.log\nSlurmdLogFile=" << d << "/slurmd.log\n"
            << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
            << "JobAcctGatherType=jobacct_gather/none\n"
            << "AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\n"
            << "SelectType=select/cons_tres\nSelectTypeParameters=CR_Core\n"
            << "SchedulerType=sched/builtin\nMpiDefault=none\nReturnToService=2\n"
            << "NodeName=" << h << " CPUs=" << cpus << " State=UNKNOWN\n"
            << "PartitionName=fcgrasp Nodes=" << h << " Default=YES MaxTime=INFINITE State=UP\n";
        ::setenv("SLURM_CONF", (dir_ / "slurm.conf").c_str(), 1);
    }

    void start_daemon(const std::string& program, const std::vector<std::string>& extra) {
        std::vector<std::string> args = {program, "-D"};
        args.insert(args.end(), extra.begin(), extra.end());
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        const std::string out = (dir_ / (fs::path(program).filename().string() + ".out")).string();
        posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT, 0644);
        posix_spawn_file_actions_adddup2(&actions, 1, 2);
        pid_t pid = -1;
        const int rc = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        ASSERT_EQ(rc, 0) << program;
        daemons_.push_back(pid);
    }

    std::string daemon_logs() const {
        return "slurmctld: " + file_text(dir_ / "slurmctld.log") +
               "\nslurmd: " + file_text(dir_ / "slurmd.log");
    }

    fs::path dir_;
    std::vector<pid_t> daemons_;
};

TEST_F(BatchSlurmTest, FourTaskArrayAndMergeEqualALocalRun) {
    const std::string slurmctld = find_program("slurmctld"), slurmd = find_program("slurmd");
    const std::string sbatch = find_program("sbatch"), squeue = find_program("squeue");
    if (slurmctld.empty() || slurmd.empty() || sbatch.empty() || squeue.empty()) {
        const char* ci = std::getenv("CI");
        const bool must_run = ::geteuid() == 0 || (ci && std::string(ci) == "true");
        if (!must_run)
            GTEST_SKIP() << "no Slurm (slurm-wlm) here; scripts/install_deps.sh installs it";
        FAIL() << "slurmctld, slurmd, sbatch or squeue not found; install slurm-wlm "
                  "(scripts/install_deps.sh)";
    }
    write_config();
    start_daemon(slurmctld, {"-i"});
    start_daemon(slurmd, {});
    // The node is up when sinfo calls it idle.
    const auto up_by = Clock::now() + std::chrono::seconds(30);
    while (capture("sinfo -h -o %t 2>/dev/null").find("idle") == std::string::npos) {
        ASSERT_LT(Clock::now(), up_by) << "the node never became idle\n" << daemon_logs();
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }

    const std::string manifest = test::write_torus_manifest(dir_ / "data", 6);
    const fs::path out = dir_ / "out", local = dir_ / "local";
    ASSERT_EQ(test::run_fcgrasp("batch " + manifest + " -o " + out.string() +
                                    " --shards 4 --slurm-script --cpus-per-task 1",
                                dir_ / "script.err"),
              0)
        << file_text(dir_ / "script.err");
    const std::string array = file_text(out / "slurm" / "array.sbatch");
    EXPECT_NE(array.find("#SBATCH --array=0-3\n"), std::string::npos) << array;
    EXPECT_NE(array.find("--shard \"${SLURM_ARRAY_TASK_ID}/4\""), std::string::npos) << array;
    const std::string submit = file_text(out / "slurm" / "submit.sh");
    EXPECT_NE(submit.find("--dependency=afterany:"), std::string::npos) << submit;
    const std::string submitted = capture("sh " + (out / "slurm" / "submit.sh").string() + " 2>&1");
    ASSERT_NE(submitted.find("merge job"), std::string::npos) << submitted << daemon_logs();

    // The local reference while the cluster works.
    ASSERT_EQ(test::run_fcgrasp("batch " + manifest + " -o " + local.string() + " --jobs 1",
                                dir_ / "local.err"),
              0);
    const auto done_by = Clock::now() + std::chrono::seconds(120);
    while (!fs::exists(out / "summary.json") || !capture("squeue -h 2>/dev/null").empty()) {
        ASSERT_LT(Clock::now(), done_by)
            << "the jobs did not finish: " << capture("squeue 2>&1") << daemon_logs();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    for (int i = 0; i < 4; ++i)
        EXPECT_TRUE(fs::exists(out / ("summary-" + std::to_string(i) + "-of-4.json")))
            << i << ": " << file_text(out / "slurm" / ("shard-" + std::to_string(i) + ".log"));
    EXPECT_NE(file_text(out / "slurm" / "merge.log").find("merged 4 of 4 shards"),
              std::string::npos)
        << file_text(out / "slurm" / "merge.log");
    const auto merged = summary_items(out / "summary.json");
    const auto reference = summary_items(local / "summary.json");
    ASSERT_EQ(reference.size(), 6u);
    ASSERT_EQ(merged.size(), reference.size());
    for (const auto& [name, it] : reference) {
        ASSERT_TRUE(merged.count(name)) << name;
        EXPECT_EQ(it["status"], "complete") << name;
        EXPECT_EQ(result_fields(merged.at(name)), result_fields(it)) << name;
    }
}

}  // namespace
}  // namespace fcgrasp
