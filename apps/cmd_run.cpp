// fcgrasp run CONFIG.yaml: source → stages → grasp search; fcgrasp stages: the stage reference.
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "pipeline/registry.hpp"
#include "pipeline/runner.hpp"

namespace fcgrasp {

Command add_run_command(CLI::App& app) {
    struct Options {
        std::string config, output;
        std::vector<std::string> overrides;
        std::string until;
        bool dump_stages = false, quiet = false, no_grasp = false;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "run",
        "Run a pipeline config: source, stages, grasp search; writes points.pcd, "
        "config.resolved.yaml, stages.json and grasps.json into the output folder");
    cmd->add_option("config", o->config, "pipeline YAML")->required();
    cmd->add_option("-o,--output", o->output, "output folder (overrides output.dir)");
    cmd->add_option("--set", o->overrides,
                    "KEY=VALUE override, e.g. grasp.half_angle_deg=15 or "
                    "stages.voxel_downsample.leaf_size=0.005");
    cmd->add_option("--until", o->until, "stop after this stage (a name, or an index)");
    cmd->add_flag("--dump-stages", o->dump_stages, "write each stage's cloud to DIR/stages/");
    cmd->add_flag("--no-grasp", o->no_grasp, "run the stages only");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
    return [o]() {
        const PipelineConfig config = load_pipeline_config(o->config, o->overrides);
        RunOptions options;
        options.output_dir = o->output;
        if (!o->until.empty()) options.until = o->until;
        options.dump_stages = o->dump_stages;
        options.grasp = !o->no_grasp;
        options.cancel = &g_interrupted;
        if (!o->quiet)
            options.progress = [](const std::string& line) {
                std::cerr << "fcgrasp run: " << line << std::endl;
            };
        const RunResult r = run_pipeline(config, options);
        if (g_interrupted) {
            std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C, nothing written"
                      << std::endl;
            return 130;
        }
        if (!o->quiet)
            std::cerr << "fcgrasp run: " << r.cloud.size()
                      << " points after the stages; outputs in " << r.output_dir << std::endl;
        return 0;
    };
}

Command add_stages_command(CLI::App& app) {
    app.add_subcommand("stages", "List every pipeline stage with its parameters");
    return []() {
        for (const StageDoc& s : stage_docs()) {
            std::cout << "- " << s.name << ": " << s.doc << "\n";
            for (const ParamDoc& p : s.params)
                std::cout << "    " << p.name << " (" << p.type << ", default " << p.default_value
                          << "): " << p.doc << "\n";
        }
        return 0;
    };
}

}  // namespace fcgrasp
