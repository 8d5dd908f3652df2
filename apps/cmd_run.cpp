// fcgrasp run CONFIG.yaml: source → stages → grasp search; fcgrasp stages: the stage reference.
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "pipeline/default_config.hpp"
#include "pipeline/registry.hpp"
#include "pipeline/runner.hpp"

namespace fcgrasp {

namespace {

std::string json_escape(const std::string& s) { return nlohmann::json(s).dump(); }

}  // namespace

Command add_run_command(CLI::App& app) {
    struct Options {
        std::string input, output, intrinsics, units;
        int count = 1200, threads = 0;
        double depth_scale = 0.0;
        std::vector<std::string> overrides;
        std::string until, hand;
        bool dump_stages = false, quiet = false, json_progress = false, no_grasp = false;
        bool no_diversity = false, no_refine = false, no_stream = false, no_prune = false,
             no_complete = false;
        ObjectChoice objects;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "run",
        "Run a pipeline: source, stages, grasp search, verification, hand filters, ranking; writes "
        "grasps.json, grasps.ply, report.png, points.pcd, config.resolved.yaml and stages.json "
        "into the output folder. Give a config (YAML) or a scan (PCD/PLY), a mesh (OBJ/STL/PLY) "
        "or a depth image (PNG/TIFF, with --intrinsics) for a default pipeline");
    cmd->add_option("input", o->input, "pipeline YAML, or a scan, mesh or depth image")->required();
    cmd->add_option("-o,--output", o->output, "output folder (overrides output.dir)");
    cmd->add_option("--set", o->overrides,
                    "KEY=VALUE override, e.g. grasp.half_angle_deg=15 or "
                    "stages.voxel_downsample.leaf_size=0.005");
    cmd->add_option("--until", o->until, "stop after this stage (a name, or an index)");
    cmd->add_flag("--dump-stages", o->dump_stages, "write each stage's cloud to DIR/stages/");
    cmd->add_flag("--no-grasp", o->no_grasp, "run the stages only");
    cmd->add_flag("--no-refine", o->no_refine,
                  "write the ranked grasps unrefined (the same as --set grasp.refine=false)");
    cmd->add_flag("--no-diversity", o->no_diversity,
                  "write near-duplicate grasps too (the same as --set grasp.diversity=false)");
    cmd->add_flag("--no-stream", o->no_stream,
                  "collect every grasp before ranking (the same as --set grasp.stream=false)");
    cmd->add_flag(
        "--no-prune", o->no_prune,
        "enumerate what the proven bound would skip (the same as --set grasp.prune=false)");
    cmd->add_flag("--no-complete", o->no_complete,
                  "leave the unseen side of a single view as it is: no complete_symmetry stage "
                  "in the default pipeline (and none in a config's)");
    cmd->add_option("--intrinsics", o->intrinsics,
                    "default pipeline of a depth image: the intrinsics file (ROS CameraInfo YAML "
                    "or JSON with fx, fy, cx, cy)");
    cmd->add_option("--depth-scale", o->depth_scale,
                    "default pipeline of a depth image: depth units per metre (1000 for "
                    "millimetres, 5000 for TUM-style depth); default: the intrinsics file's "
                    "depth scale (BOP camera.json, PCL grabber XML), else millimetres")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--units", o->units,
                    "default pipeline: the file's units, m or mm (default: mm when the bounding "
                    "box is over 5 units across)");
    cmd->add_option("--count", o->count, "default pipeline: points given to the search")
        ->capture_default_str();
    cmd->add_option("--threads", o->threads,
                    "worker threads for the whole run, 0 = all cores (a cap: it does not change "
                    "the config or the results)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--pick-pixel", o->objects.pick_pixel,
                    "grasp only the object under pixel U,V (column, row) of a depth image or an "
                    "organised PCD");
    cmd->add_option("--pick-point", o->objects.pick_point,
                    "grasp only the object nearest X,Y,Z (world frame, metres; the camera frame "
                    "for a depth image without a pose)");
    cmd->add_option("--object-mask", o->objects.object_mask,
                    "a detector's label image (8/16-bit PNG, the depth image's size): each "
                    "non-zero value is one object, grasped on its own");
    cmd->add_option("--max-objects", o->objects.max_objects,
                    "grasp the largest N objects of the frame (default 16)");
    cmd->add_option("--hand", o->hand,
                    "write only grasps this hand can make: allegro_right (shipped), or a URDF "
                    "whose four leaf links are the tips (the config's `hand:` gives more); each "
                    "grasp gets its palm pose and joint angles");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
    cmd->add_flag("--json-progress", o->json_progress,
                  "progress on stderr as one JSON object per line");
    return [o]() {
        if (o->no_diversity) o->overrides.push_back("grasp.diversity=false");
        if (o->no_refine) o->overrides.push_back("grasp.refine=false");
        if (o->no_stream) o->overrides.push_back("grasp.stream=false");
        if (o->no_prune) o->overrides.push_back("grasp.prune=false");
        for (std::string& a : object_choice_overrides(o->objects))
            o->overrides.push_back(std::move(a));
        RunInput in;
        in.input = o->input;
        in.overrides = o->overrides;
        in.defaults.intrinsics = o->intrinsics;
        in.defaults.units = o->units;
        in.defaults.count = o->count;
        in.defaults.depth_units_per_m = o->depth_scale;
        in.defaults.complete = !o->no_complete;
        std::string note;
        PipelineConfig config = run_input_config(in, &note);
        if (!o->hand.empty()) set_hand(config, hand_spec(o->hand, ".", "hand"));
        if (!note.empty() && !o->quiet && !o->json_progress)
            std::cerr << "fcgrasp run: no config given; " << o->input << " is " << note
                      << " (the pipeline is written to config.resolved.yaml)" << std::endl;
        // A cap on the whole process's worker threads: `fcgrasp batch --jobs J` gives each of its
        // J runs a share of the cores without changing their configs (the search's results do
        // not depend on its thread count).
        std::optional<tbb::global_control> cap;
        if (o->threads > 0)
            cap.emplace(tbb::global_control::max_allowed_parallelism,
                        static_cast<std::size_t>(o->threads));
        RunOptions options;
        options.output_dir = o->output;
        if (!o->until.empty()) options.until = o->until;
        options.dump_stages = o->dump_stages;
        options.grasp = !o->no_grasp;
        options.cancel = &g_interrupted;
        if (o->json_progress) {
            options.progress = [](const RunProgress& p) {
                std::cerr << "{\"event\": \"progress\", \"step\": " << json_escape(p.step)
                          << ", \"points\": " << p.points << ", \"grasps\": " << p.grasps
                          << ", \"cells_fraction\": " << p.cells_fraction
                          << ", \"elapsed_s\": " << p.elapsed_s
                          << ", \"message\": " << json_escape(p.message) << "}" << std::endl;
            };
        } else if (!o->quiet) {
            options.progress = [](const RunProgress& p) {
                char t[32];
                std::snprintf(t, sizeof(t), "%7.2f s", p.elapsed_s);
                std::cerr << "fcgrasp run: [" << t << "] " << p.message << std::endl;
            };
        }
        const RunResult r = run_pipeline(config, options);
        if (g_interrupted) {
            std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C, nothing written"
                      << std::endl;
            return 130;
        }
        const std::filesystem::path dir(r.output_dir);
        if (o->json_progress) {
            nlohmann::json done = {{"event", "done"},
                                   {"output_dir", r.output_dir},
                                   {"points", r.cloud.size()},
                                   {"seconds", r.total_seconds}};
            if (r.grasps) {
                done["grasps_json"] = (dir / "grasps.json").string();
                done["report_png"] = (dir / "report.png").string();
                done["num_grasps"] = r.grasps->stats.num_grasps;
                done["num_output"] = r.grasps->grasps.size();
            }
            std::cerr << done.dump() << std::endl;
        } else if (!o->quiet) {
            std::cerr << "fcgrasp run: " << r.cloud.size()
                      << " points after the stages; outputs in " << r.output_dir << std::endl;
            if (r.grasps) {
                std::cerr << "fcgrasp run: " << r.grasps->grasps.size() << " grasps ranked of "
                          << r.grasps->stats.num_grasps << " found" << std::endl;
                std::cerr << "fcgrasp run: grasps: " << (dir / "grasps.json").string() << std::endl;
                if (std::filesystem::exists(dir / "report.png"))
                    std::cerr << "fcgrasp run: report: " << (dir / "report.png").string()
                              << std::endl;
            }
        }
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
