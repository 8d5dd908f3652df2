// fcgrasp batch MANIFEST -o DIR: one `fcgrasp run` per item (a child process each, so a crash or
// a bad item costs only that item), resumable, sharded, with a summary; --merge folds the shards'
// summaries; --slurm-script writes a Slurm job array and its merge job.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <tbb/info.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <thread>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "io/atomic_file.hpp"
#include "pipeline/batch_manifest.hpp"
#include "pipeline/batch_summary.hpp"
#include "pipeline/output_folder.hpp"

extern char** environ;

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// The signal that stopped the batch (SIGINT or SIGTERM, what Slurm sends at its time limit).
std::atomic<int> g_batch_signal{0};

void on_stop_signal(int sig) {
    g_batch_signal = sig;
    g_interrupted = true;
}

/// How long stopped children get to finish on their own (they poll the cancel flag every few
/// milliseconds) before they are killed, so the batch ends within a second.
constexpr double kStopGraceS = 0.7;

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string self_binary() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw InputError("batch", "cannot find its own binary (/proc/self/exe)");
    return p.string();
}

/// A word for a POSIX shell, single-quoted when it needs to be.
std::string shell_word(const std::string& s) {
    if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789_-./=:,+@%") == std::string::npos)
        return s;
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

/// The message of a failed run: its last "fcgrasp: error: " line without the prefix, else its
/// last line.
std::string failure_message(const std::string& log, int code) {
    std::ifstream in(log);
    std::string last, error;
    for (std::string line; std::getline(in, line);) {
        if (line.empty()) continue;
        last = line;
        if (line.rfind("fcgrasp: error: ", 0) == 0) error = line.substr(16);
    }
    if (!error.empty()) return error;
    if (!last.empty()) return last;
    return "fcgrasp run exited with code " + std::to_string(code);
}

struct Options {
    std::string manifest, output, shard, merge, slurm_partition;
    std::vector<std::string> overrides, slurm_options;
    int jobs = 1, shards = 0, cpus_per_task = 0;
    bool slurm_script = false, quiet = false;
};

/// One running item.
struct Child {
    std::size_t record = 0;  ///< index into the records
    Clock::time_point start;
};

class Batch {
  public:
    Batch(const Options& o, BatchManifest manifest)
        : o_(o), manifest_(std::move(manifest)), dir_(fs::absolute(o.output).lexically_normal()) {
        if (!o.shard.empty()) shard_ = parse_batch_shard(o.shard);
        items_ = batch_shard_items(manifest_, shard_.value_or(BatchShard{}));
        const int cores = std::max(1, tbb::info::default_concurrency());
        jobs_ = std::max(1, o.jobs);
        if (jobs_ > cores) {
            say("--jobs " + std::to_string(jobs_) + " is more than the " + std::to_string(cores) +
                " cores this process may use; running " + std::to_string(cores) + " at once");
            jobs_ = cores;
        }
        threads_ = cores / jobs_;
        fs::create_directories(dir_ / ".fcgrasp-batch" / "logs");
        binary_ = self_binary();
    }

    int run() {
        std::vector<std::size_t> queue;
        for (const BatchItem& it : items_) {
            BatchRecord r;
            r.index = it.index;
            r.item = it.id;
            r.name = it.name;
            records_.push_back(r);
            if (already_complete(it, records_.back())) continue;
            queue.push_back(records_.size() - 1);
        }
        total_ = records_.size();
        done_ = total_ - queue.size();
        say(std::to_string(total_) + " items" + (shard_ ? " in shard " + o_.shard : std::string()) +
            ", " + std::to_string(done_) + " already complete; running " +
            std::to_string(queue.size()) + ", " + std::to_string(jobs_) + " at once with " +
            std::to_string(threads_) + " thread(s) each");
        start_ = Clock::now();
        std::size_t next = 0;
        std::optional<Clock::time_point> stop_sent;
        while (next < queue.size() || !running_.empty()) {
            if (g_interrupted && !stop_sent) {
                stop_sent = Clock::now();
                for (const auto& [pid, c] : running_) ::kill(pid, SIGINT);
            }
            if (stop_sent && seconds_since(*stop_sent) > kStopGraceS)
                for (const auto& [pid, c] : running_) ::kill(pid, SIGKILL);
            while (!g_interrupted && next < queue.size() &&
                   running_.size() < static_cast<std::size_t>(jobs_))
                launch(queue[next++]);
            if (g_interrupted && running_.empty()) break;
            reap();
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        write_batch_summary(dir_.string(), batch_summary_stem(shard_), records_, manifest_.path,
                            shard_);
        const std::string summary = (dir_ / (batch_summary_stem(shard_) + ".csv")).string();
        if (g_interrupted) {
            const int sig = g_batch_signal ? g_batch_signal.load() : SIGINT;
            std::cerr << "fcgrasp: error: interrupted: stopped by "
                      << (sig == SIGTERM ? "SIGTERM" : "Ctrl-C") << " after " << done_ << " of "
                      << total_ << " items; every item's folder is complete or unchanged; run "
                      << "the same command again to finish (" << summary << ")" << std::endl;
            return 128 + sig;
        }
        say(std::to_string(done_) + "/" + std::to_string(total_) + " done, " +
            std::to_string(failed_) + " failed; summary: " + summary);
        return failed_ ? 4 : 0;
    }

  private:
    void say(const std::string& line) const {
        if (!o_.quiet) std::cerr << "fcgrasp batch: " << line << std::endl;
    }

    fs::path folder(const BatchRecord& r) const { return dir_ / r.name; }
    fs::path log(const BatchRecord& r) const {
        return dir_ / ".fcgrasp-batch" / "logs" / (r.name + ".log");
    }

    /// Skips an item whose folder holds its result; else says why it runs again.
    bool already_complete(const BatchItem& it, BatchRecord& r) {
        if (!fs::exists(folder(r))) return false;
        std::string why;
        try {
            why = why_not_complete(folder(r).string(),
                                   run_input_config(batch_run_input(it, o_.overrides)));
            if (why.empty()) read_batch_result(folder(r).string(), r);
        } catch (const std::exception& e) {
            why = e.what();  // a bad config: its run says so, with its exit code
        }
        if (!why.empty()) {
            say(r.name + ": running again: " + why);
            return false;
        }
        r.status = "complete";
        r.exit_code = 0;
        return true;
    }

    void launch(std::size_t record) {
        BatchRecord& r = records_[record];
        const BatchItem& it = items_[record];
        std::vector<std::string> args = {binary_,
                                         "run",
                                         it.input,
                                         "-o",
                                         folder(r).string(),
                                         "-q",
                                         "--threads",
                                         std::to_string(threads_)};
        if (!is_pipeline_config(it.input)) {
            const DefaultPipelineOptions& d = it.defaults;
            if (!d.intrinsics.empty()) args.insert(args.end(), {"--intrinsics", d.intrinsics});
            if (!d.units.empty()) args.insert(args.end(), {"--units", d.units});
            if (d.depth_units_per_m > 0)
                args.insert(args.end(), {"--depth-scale", std::to_string(d.depth_units_per_m)});
            args.insert(args.end(), {"--count", std::to_string(d.count)});
        }
        for (const std::string& s : batch_run_input(it, o_.overrides).overrides)
            args.insert(args.end(), {"--set", s});
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
        posix_spawn_file_actions_addopen(&actions, 2, log(r).c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        pid_t pid = -1;
        const int rc = ::posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) throw InputError("batch", "cannot start " + binary_ + ": " + strerror(rc));
        running_[pid] = Child{record, Clock::now()};
    }

    void reap() {
        for (;;) {
            int status = 0;
            const pid_t pid = ::waitpid(-1, &status, WNOHANG);
            if (pid <= 0) return;
            const auto c = running_.find(pid);
            if (c == running_.end()) continue;
            finish(pid, c->second, status);
            running_.erase(c);
        }
    }

    void finish(pid_t pid, const Child& c, int status) {
        BatchRecord& r = records_[c.record];
        r.ran = true;
        r.wall_seconds = seconds_since(c.start);
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        r.exit_code = code;
        if (code == 0) {
            try {
                read_batch_result(folder(r).string(), r);
                r.status = "complete";
            } catch (const std::exception& e) {
                r.status = "failed";
                r.reason = std::string("fcgrasp run exited 0 but left no result: ") + e.what();
            }
        } else if (g_interrupted) {
            r.status = "interrupted";
            r.reason = "stopped by the batch's signal; its folder is unchanged";
            remove_staging(r, pid);
        } else {
            r.status = "failed";
            r.reason = WIFSIGNALED(status)
                           ? "fcgrasp run was killed by signal " +
                                 std::to_string(WTERMSIG(status)) + " (see " + log(r).string() + ")"
                           : failure_message(log(r).string(), code);
            remove_staging(r, pid);
        }
        if (r.status == "interrupted") return;
        ++done_;
        if (r.status == "failed") ++failed_;
        const double minutes = seconds_since(start_) / 60.0;
        ++ran_;
        char rate[32];
        std::snprintf(rate, sizeof(rate), "%.1f", minutes > 0 ? ran_ / minutes : 0.0);
        say("[" + std::to_string(done_) + "/" + std::to_string(total_) + "] " + r.name + ": " +
            (r.status == "complete" ? std::to_string(r.grasps_written) + " grasps"
                                    : "failed (exit " + std::to_string(code) + "): " + r.reason) +
            "; " + rate + " items/min, " + std::to_string(failed_) + " failed");
    }

    /// A killed run leaves its private folder (OutputFolder) beside the target; its process is
    /// gone, so it is removed now rather than by the item's next run.
    void remove_staging(const BatchRecord& r, pid_t pid) const {
        const std::string prefix = ".fcgrasp-tmp-" + r.name + "-";
        const std::string suffix = "-" + std::to_string(pid);
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(dir_, ec)) {
            const std::string n = e.path().filename().string();
            if (n.rfind(prefix, 0) == 0 && n.size() > suffix.size() &&
                n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
                fs::remove_all(e.path(), ec);
        }
    }

    const Options& o_;
    BatchManifest manifest_;
    const fs::path dir_;
    std::optional<BatchShard> shard_;
    std::vector<BatchItem> items_;
    std::vector<BatchRecord> records_;
    std::map<pid_t, Child> running_;
    std::string binary_;
    int jobs_ = 1, threads_ = 1;
    std::size_t total_ = 0, done_ = 0, failed_ = 0, ran_ = 0;
    Clock::time_point start_;
};

/// DIR/slurm/array.sbatch (one shard per array task), DIR/slurm/merge.sbatch and
/// DIR/slurm/submit.sh, which submits both, the merge after the array whatever its outcome.
int write_slurm_scripts(const Options& o) {
    if (o.shards < 1) throw InputError("--shards", "the Slurm array needs --shards N >= 1");
    const fs::path dir = fs::absolute(o.output).lexically_normal();
    const fs::path slurm = dir / "slurm";
    fs::create_directories(slurm);
    const std::string binary = shell_word(self_binary());
    const std::string n = std::to_string(o.shards);
    const int cpus = o.cpus_per_task > 0 ? o.cpus_per_task : o.jobs;
    std::string head = "#!/bin/bash\n";
    const auto sbatch_lines = [&](const std::string& name, const std::string& log) {
        std::string s = "#SBATCH --job-name=" + name + "\n#SBATCH --output=" + log + "\n";
        if (!o.slurm_partition.empty()) s += "#SBATCH --partition=" + o.slurm_partition + "\n";
        for (const std::string& opt : o.slurm_options) s += "#SBATCH " + opt + "\n";
        return s;
    };
    std::string command = binary + " batch " +
                          shell_word(fs::absolute(o.manifest).lexically_normal().string()) +
                          " -o " + shell_word(dir.string()) + " --shard \"${SLURM_ARRAY_TASK_ID}/" +
                          n + "\" --jobs " + std::to_string(o.jobs);
    for (const std::string& s : o.overrides) command += " --set " + shell_word(s);
    const std::string array =
        head + "#SBATCH --array=0-" + std::to_string(o.shards - 1) +
        "\n#SBATCH --cpus-per-task=" + std::to_string(cpus) + "\n" +
        sbatch_lines("fcgrasp-batch", (slurm / "shard-%a.log").string()) +
        "# Each task is one shard; a rerun skips the items already complete.\nexec " + command +
        "\n";
    const std::string merge = head + "#SBATCH --cpus-per-task=1\n" +
                              sbatch_lines("fcgrasp-merge", (slurm / "merge.log").string()) +
                              "exec " + binary + " batch --merge " + shell_word(dir.string()) +
                              " --shards " + n + "\n";
    const std::string submit =
        "#!/bin/sh\n# Submits the shards as a job array and the merge after it, whatever the "
        "shards' outcome.\nset -eu\narray=$(sbatch --parsable " +
        shell_word((slurm / "array.sbatch").string()) +
        ")\narray=${array%%;*}\nmerge=$(sbatch --parsable --dependency=afterany:\"$array\" " +
        shell_word((slurm / "merge.sbatch").string()) +
        ")\necho \"fcgrasp batch: array job $array (" + n + " shards), merge job ${merge%%;*}\"\n";
    write_file_atomically((slurm / "array.sbatch").string(), array);
    write_file_atomically((slurm / "merge.sbatch").string(), merge);
    write_file_atomically((slurm / "submit.sh").string(), submit);
    fs::permissions(slurm / "submit.sh", fs::perms::owner_exec | fs::perms::group_exec,
                    fs::perm_options::add);
    std::cout << (slurm / "submit.sh").string() << std::endl;
    if (!o.quiet)
        std::cerr << "fcgrasp batch: wrote " << (slurm / "array.sbatch").string() << " and "
                  << (slurm / "merge.sbatch").string() << "; submit both with "
                  << (slurm / "submit.sh").string() << std::endl;
    return 0;
}

int merge(const Options& o) {
    const BatchMerge m = merge_batch_summaries(o.merge, static_cast<std::size_t>(o.shards));
    std::size_t complete = 0;
    for (const BatchRecord& r : m.records) complete += r.status == "complete";
    std::string missing;
    for (std::size_t i : m.missing) missing += " " + std::to_string(i);
    if (!o.quiet)
        std::cerr << "fcgrasp batch: merged " << m.shards - m.missing.size() << " of " << m.shards
                  << " shards: " << complete << " of " << m.records.size()
                  << " items complete into " << (fs::path(o.merge) / "summary.csv").string()
                  << (missing.empty() ? "" : "; no summary of shard(s)" + missing) << std::endl;
    return m.all_complete() ? 0 : 4;
}

}  // namespace

Command add_batch_command(CLI::App& app) {
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "batch",
        "Run every item of a manifest (configs, scans, meshes, depth images or globs; text, YAML "
        "or CSV) into DIR/<item>/, skipping items already complete; DIR/summary.csv and .json "
        "list every item. Exit 0 all complete, 4 some failed, 2 bad manifest, 130/143 stopped");
    cmd->add_option("manifest", o->manifest, "the manifest: text (one item a line), YAML or CSV");
    cmd->add_option("-o,--output", o->output, "the batch's folder: one folder per item inside");
    cmd->add_option("--shard", o->shard,
                    "I/N: only the items whose id hashes to shard I of N (0 <= I < N); the "
                    "summary is DIR/summary-I-of-N.csv");
    cmd->add_option("-j,--jobs", o->jobs, "items run at once, splitting the cores between them")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--set", o->overrides,
                    "KEY=VALUE override for every item (an item's own overrides win)");
    cmd->add_option("--merge", o->merge,
                    "DIR: fold the shards' summaries in DIR into DIR/summary.csv and .json");
    cmd->add_option("--shards", o->shards,
                    "N: the shards of --merge (default: the only N present) or of the Slurm "
                    "array")
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--slurm-script", o->slurm_script,
                  "write DIR/slurm/array.sbatch (--shards tasks), merge.sbatch and submit.sh "
                  "instead of running");
    cmd->add_option("--partition", o->slurm_partition, "--slurm-script: the Slurm partition");
    cmd->add_option("--cpus-per-task", o->cpus_per_task,
                    "--slurm-script: cores per array task (default: --jobs)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--sbatch", o->slurm_options,
                    "--slurm-script: another #SBATCH line, e.g. --sbatch=--time=01:00:00");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
    return [o]() {
        if (!o->merge.empty()) {
            if (!o->manifest.empty() || !o->output.empty())
                throw InputError("--merge", "takes only the folder: fcgrasp batch --merge DIR");
            return merge(*o);
        }
        if (o->manifest.empty()) throw InputError("batch", "give a MANIFEST (or --merge DIR)");
        if (o->output.empty()) throw InputError("batch", "give the batch's folder with -o DIR");
        if (o->slurm_script) {
            load_batch_manifest(o->manifest);  // a bad manifest fails now, not on the cluster
            return write_slurm_scripts(*o);
        }
        if (o->shards) throw InputError("--shards", "goes with --merge or --slurm-script");
        if (!o->shard.empty()) parse_batch_shard(o->shard);  // usage before the manifest
        // SIGTERM is what Slurm sends at a time limit: both stop the batch the same way.
        std::signal(SIGINT, on_stop_signal);
        std::signal(SIGTERM, on_stop_signal);
        Batch batch(*o, load_batch_manifest(o->manifest));
        return batch.run();
    };
}

}  // namespace fcgrasp
