#include "pipeline/runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "filters/reachability.hpp"
#include "grasp/error.hpp"
#include "pipeline/io/cloud_pcd.hpp"
#include "pipeline/io/grasp_json.hpp"
#include "pipeline/io/grasps_ply.hpp"
#include "pipeline/optional_output.hpp"
#include "pipeline/provenance.hpp"
#include "pipeline/source.hpp"
#include "report/report.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// The points with finite positions and normals: what the search gets and points.pcd holds.
std::vector<std::uint32_t> searchable(const Cloud& c) {
    std::vector<std::uint32_t> keep;
    for (std::size_t i = 0; i < c.size(); ++i)
        if (c.positions[i].allFinite() && c.normals[i].allFinite())
            keep.push_back(static_cast<std::uint32_t>(i));
    return keep;
}

/// The index of the stage `until` names: a stage name (its only occurrence) or an index.
std::size_t until_index(const PipelineConfig& config, const std::string& until) {
    std::optional<std::size_t> found;
    for (std::size_t i = 0; i < config.stages.size(); ++i) {
        if (config.stages[i]->name() != until) continue;
        if (found)
            throw InputError(
                "--until", "stage '" + until + "' appears more than once; give its index instead");
        found = i;
    }
    if (found) return *found;
    char* end = nullptr;
    const long i = std::strtol(until.c_str(), &end, 10);
    if (end && *end == '\0' && !until.empty() && i >= 0 &&
        static_cast<std::size_t>(i) < config.stages.size())
        return static_cast<std::size_t>(i);
    throw InputError("--until", "'" + until + "' is neither a stage of the config nor an index");
}

}  // namespace

RunResult run_pipeline(const PipelineConfig& config, const RunOptions& options) {
    const auto start = Clock::now();
    RunResult r;
    r.output_dir = options.output_dir.empty() ? config.output_dir : options.output_dir;
    const std::size_t last = options.until ? until_index(config, *options.until)
                                           : config.stages.size() - (config.stages.empty() ? 0 : 1);
    const auto say = [&](const std::string& step, std::size_t points, const std::string& line) {
        if (!options.progress) return;
        RunProgress p;
        p.step = step;
        p.points = points;
        p.elapsed_s = seconds_since(start);
        p.message = line;
        options.progress(p);
    };

    // Outputs go to a private folder first and are moved into place together at the end.
    std::ostringstream id;
    id << std::hex << std::chrono::system_clock::now().time_since_epoch().count() << "-"
       << ::getpid();
    const std::string run_id = id.str();
    const fs::path out_dir(r.output_dir);
    const fs::path tmp = out_dir / (".tmp-" + run_id);
    std::error_code ec;
    fs::create_directories(tmp, ec);
    if (ec) throw InputError(r.output_dir, "cannot create the output folder: " + ec.message());
    struct Cleanup {
        fs::path dir;
        bool keep = false;
        ~Cleanup() {
            std::error_code e;
            if (!keep) fs::remove_all(dir, e);
        }
    } cleanup{tmp};

    nlohmann::json stages_json = nlohmann::json::array();
    const auto t_source = Clock::now();
    SourceResult source = load_source(config.source);
    r.source_seconds = seconds_since(t_source);
    r.source_points = source.cloud.size();
    r.source_dropped_non_finite = source.dropped_non_finite;
    say("source", r.source_points,
        "source: " + std::to_string(r.source_points) + " points" +
            (r.source_dropped_non_finite
                 ? " (" + std::to_string(r.source_dropped_non_finite) + " non-finite dropped)"
                 : ""));
    if (options.dump_stages) fs::create_directories(tmp / "stages");

    Cloud cloud = std::move(source.cloud);
    // A valid source with no points (an all-zero depth image, a mesh of zero-area faces) is not
    // an error: the stages are skipped and the result says why.
    const bool empty_source = std::none_of(cloud.positions.begin(), cloud.positions.end(),
                                           [](const Eigen::Vector3d& p) { return p.allFinite(); });
    if (empty_source && source.empty_reason.empty())
        source.empty_reason =
            "the source gave no valid points: every reading is missing or not finite (a depth "
            "image of zeros has none); check the file and its depth_scale";
    for (std::size_t i = 0; i < config.stages.size() && (config.stages.empty() || i <= last); ++i) {
        if (options.cancel && options.cancel->load()) throw InputError("interrupted", "stopped");
        const PipelineStage& stage = *config.stages[i];
        StageRecord rec;
        rec.name = stage.name();
        rec.points_in = cloud.size();
        const auto t = Clock::now();
        if (empty_source) rec.report.add("skipped_empty_input", 1);
        Cloud next = empty_source ? cloud : stage.run(cloud, rec.report);
        rec.seconds = seconds_since(t);
        rec.points_out = next.size();
        cloud = std::move(next);
        say(rec.name, rec.points_out,
            rec.name + ": " + std::to_string(rec.points_in) + " -> " +
                std::to_string(rec.points_out) + " points");
        if (options.dump_stages) {
            std::ostringstream name;
            name << std::setw(2) << std::setfill('0') << i << "_" << rec.name << ".pcd";
            write_cloud_pcd((tmp / "stages" / name.str()).string(), cloud);
        }
        nlohmann::json s = {{"name", rec.name},
                            {"points_in", rec.points_in},
                            {"points_out", rec.points_out},
                            {"seconds", rec.seconds}};
        for (const auto& [k, v] : rec.report.counters) s[k] = v;
        stages_json.push_back(s);
        r.stages.push_back(std::move(rec));
    }
    r.cloud = cloud;

    const bool cut = options.until && last + 1 < config.stages.size();
    if (options.grasp && !cut) {
        if (!empty_source && (!cloud.has_normals() || !cloud.normals_inward))
            throw InputError(config.path.empty() ? "grasp" : config.path,
                             "the search needs inward normals and the source has none; end the "
                             "stages with estimate_normals and orient_normals");
        // The search and points.pcd get the same points, so grasp indices refer to points.pcd.
        const std::vector<std::uint32_t> keep = searchable(cloud);
        if (keep.size() != cloud.size()) cloud = cloud.subset(keep);
        SurfacePoints points;
        points.positions = cloud.positions;
        points.normals = cloud.normals;
        PlanParams plan = config.grasp;
        plan.search.cancel = options.cancel;
        if (options.progress)
            plan.search.progress = [&](const SearchProgress& sp) {
                RunProgress p;
                p.step = "search";
                p.points = points.size();
                p.grasps = sp.grasps;
                p.cells_fraction =
                    sp.cells_total ? static_cast<double>(sp.cells_done) / sp.cells_total : 1.0;
                p.elapsed_s = seconds_since(start);
                p.message = "search: " + std::to_string(sp.cells_done) + "/" +
                            std::to_string(sp.cells_total) + " cells, " +
                            std::to_string(sp.grasps) + " grasps";
                options.progress(p);
            };
        say("grasp", points.size(),
            "grasp: searching " + std::to_string(points.size()) + " points");
        nlohmann::json doc;
        if (points.size() >= 4) {
            // Per-point finger reachability against the dense object points and the table.
            ReachabilityParams reach;
            reach.finger_length = plan.hand.finger_length > 0 ? plan.hand.finger_length
                                                              : 0.5 * points_diagonal(points);
            plan.hand.finger_length = reach.finger_length;
            std::vector<std::uint8_t> reachable;
            if (reach.finger_length > 0)
                reachable = contact_reachability(
                    points.positions, points.normals,
                    cloud.dense_positions.empty() ? cloud.positions : cloud.dense_positions,
                    cloud.support_plane, reach);
            r.grasps = plan_grasps(points, plan, reachable);
            doc = grasps_document(points, plan, *r.grasps);
            const PlanStats& st = r.grasps->stats;
            std::string stopped;
            if (st.stopped_early == "grasp_limit")
                stopped = "; stopped early at grasp.max_grasps_in_memory = " +
                          std::to_string(plan.search.max_grasps_in_memory) +
                          " grasps (memory): raise it, or bound the run with grasp.max_grasps "
                          "or grasp.time_budget_s";
            else if (!st.stopped_early.empty())
                stopped = "; stopped early: " + st.stopped_early + " (the first " +
                          std::to_string(st.search.cells_completed) + " of " +
                          std::to_string(st.search.top_level_cells) + " top-level cells)";
            say("grasp", points.size(),
                "grasp: " + std::to_string(st.num_grasps) + " grasps found, " +
                    std::to_string(r.grasps->grasps.size()) + " in the output" + stopped);
        } else {
            const std::string why =
                !source.empty_reason.empty()
                    ? source.empty_reason
                    : "only " + std::to_string(points.size()) +
                          " points reached the search; it needs at least 4: loosen the stages' "
                          "filters or check the source";
            doc = {{"format", "fcgrasp.grasps/1"},
                   {"units", "m"},
                   {"grasps", nlohmann::json::array()},
                   {"stats", {{"num_points", points.size()}, {"num_grasps", 0}}},
                   {"reason", why}};
        }
        if (options.cancel && options.cancel->load()) throw InputError("interrupted", "stopped");
        doc["run_id"] = run_id;
        doc["provenance"] = provenance(config);
        // The PLY and the picture are best effort: a failure is a warning in grasps.json, which
        // is therefore written last.
        std::vector<std::string> warnings;
        std::string written = "grasps.json";
        if (points.size() > 0) {
            if (write_optional_output(
                    "grasps.ply",
                    [&] {
                        write_grasps_ply((tmp / "grasps.ply").string(), points.positions,
                                         points.normals, doc);
                    },
                    warnings))
                written += ", grasps.ply";
            if (write_optional_output(
                    "report.png",
                    [&] {
                        write_report_png((tmp / "report.png").string(), points.positions,
                                         points.normals, doc);
                    },
                    warnings))
                written += ", report.png";
        }
        doc["warnings"] = warnings;
        write_json_atomically((tmp / "grasps.json").string(), doc);
        for (const std::string& w : warnings) say("outputs", points.size(), "warning: " + w);
        say("outputs", points.size(), "outputs: " + written);
    }
    if (options.cancel && options.cancel->load()) throw InputError("interrupted", "stopped");
    r.total_seconds = seconds_since(start);

    write_cloud_pcd((tmp / "points.pcd").string(), cloud, "fcgrasp run_id " + run_id);
    {
        std::ofstream yaml(tmp / "config.resolved.yaml");
        yaml << "# fcgrasp run_id " << run_id << "\n" << config.resolved << "\n";
    }
    nlohmann::json stages_doc = {{"run_id", run_id},
                                 {"source",
                                  {{"points", r.source_points},
                                   {"dropped_non_finite", r.source_dropped_non_finite},
                                   {"dropped_degenerate_faces", source.dropped_degenerate_faces},
                                   {"seconds", r.source_seconds}}},
                                 {"stages", stages_json},
                                 {"total_seconds", r.total_seconds}};
    std::ofstream(tmp / "stages.json") << stages_doc.dump(1) << "\n";

    // Move the set into place: old outputs of these names are replaced together.
    fs::create_directories(out_dir);
    for (const auto& entry : fs::directory_iterator(tmp)) {
        const fs::path target = out_dir / entry.path().filename();
        fs::remove_all(target, ec);
        fs::rename(entry.path(), target, ec);
        if (ec) throw InputError(r.output_dir, "cannot move outputs into place: " + ec.message());
    }
    return r;
}

}  // namespace fcgrasp
