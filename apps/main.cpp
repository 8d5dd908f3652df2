// build/bin/fcgrasp: parse, run, catch, exit code (0 ok, 1 internal, 2 bad input, 3 verify
// failed, 4 some batch items failed, 130 interrupted, 143 batch stopped by SIGTERM).
#include <csignal>
#include <iostream>
#include <map>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "pipeline/provenance.hpp"

namespace fcgrasp {
std::atomic<bool> g_interrupted{false};
}

namespace {

void on_sigint(int) { fcgrasp::g_interrupted = true; }

int fail(const std::string& subject, const std::string& message, int code) {
    std::cerr << "fcgrasp: error: " << subject << ": " << message << std::endl;
    return code;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "fcgrasp: 4-fingered force-closure grasps from surface points (Niparnan & Sudsang)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("fcgrasp ") + fcgrasp::program_version());
    std::map<CLI::App*, fcgrasp::Command> commands;
    for (auto add :
         {fcgrasp::add_grasp_command, fcgrasp::add_verify_command, fcgrasp::add_bench_command,
          fcgrasp::add_sample_command, fcgrasp::add_run_command, fcgrasp::add_stages_command,
          fcgrasp::add_render_command, fcgrasp::add_report_command, fcgrasp::add_batch_command}) {
        const std::size_t before = app.get_subcommands({}).size();
        fcgrasp::Command run = add(app);
        commands[app.get_subcommands({})[before]] = std::move(run);
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        return fail("usage", std::string(e.what()) + " (see fcgrasp --help)", 2);
    }
    std::signal(SIGINT, on_sigint);
    try {
        for (auto& [sub, run] : commands)
            if (sub->parsed()) return run();
        return fail("usage", "no command given", 2);
    } catch (const fcgrasp::InputError& e) {
        // A stage or the runner gives up on Ctrl-C by throwing; that is an interruption, not bad
        // input.
        if (fcgrasp::g_interrupted)
            return fail("interrupted", "stopped by Ctrl-C, nothing written", 130);
        return fail(e.subject(), e.message(), 2);
    } catch (const std::exception& e) {
        return fail("internal", e.what(), 1);
    }
}
