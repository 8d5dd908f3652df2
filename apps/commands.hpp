#pragma once
/// The subcommands of build/bin/fcgrasp. Each registers its options on the CLI11 app and returns
/// the function that runs it (returning the exit code; errors are thrown as InputError).
#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>

namespace fcgrasp {

using Command = std::function<int()>;

/// Set by SIGINT; long-running commands poll it and exit 130.
extern std::atomic<bool> g_interrupted;

Command add_grasp_command(CLI::App& app);
Command add_verify_command(CLI::App& app);
Command add_bench_command(CLI::App& app);
Command add_sample_command(CLI::App& app);
Command add_run_command(CLI::App& app);
Command add_stages_command(CLI::App& app);
Command add_render_command(CLI::App& app);
Command add_report_command(CLI::App& app);
Command add_batch_command(CLI::App& app);

}  // namespace fcgrasp
