#pragma once
/// Runs a configured pipeline: source → stages → (optionally) the grasp search; writes outputs.
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "grasp/planner.hpp"
#include "pipeline/config.hpp"

namespace fcgrasp {

/// One progress event of a run: a finished step, or a snapshot of the running search.
struct RunProgress {
    std::string step;           ///< "source", a stage name, "grasp", "filters", "outputs"
    std::size_t points = 0;     ///< points after the step (or entering the search)
    std::uint64_t grasps = 0;   ///< distinct grasps found so far (search steps)
    double cells_fraction = 0;  ///< search: share of top-level cells done, [0, 1]
    double elapsed_s = 0.0;     ///< since the run started
    std::string message;        ///< one line for a person
};

/// The progress event of a search snapshot (step "search"), `elapsed_s` since the run started.
RunProgress search_progress(const SearchProgress& sp, std::size_t points, double elapsed_s);

struct RunOptions {
    std::string output_dir;  ///< overrides config.output_dir when not empty
    /// Stop after this stage (a name, or an index): no search, the points after it are written.
    std::optional<std::string> until;
    bool dump_stages = false;  ///< write each stage's cloud to DIR/stages/NN_name.pcd
    bool grasp = true;         ///< run the grasp search after the stages
    /// Write the output folder (false: in-process use such as the Python module; the documents
    /// are still in the result, and dump_stages is refused).
    bool write_outputs = true;
    const std::atomic<bool>* cancel = nullptr;
    std::function<void(const RunProgress&)> progress;  ///< per step and about every 0.5 s of search
};

struct StageRecord {
    std::string name;
    std::size_t points_in = 0, points_out = 0;
    double seconds = 0.0;
    StageReport report;
    /// Stages after segment_objects run once per object: each object's counters and notes.
    std::vector<nlohmann::json> per_object;
};

struct RunResult {
    Cloud cloud;              ///< after the last stage run
    PipelineContext context;  ///< what the source and the stages left in it
    /// Valid points of the source (before a depth range done at the pixel) and the invalid ones
    /// it dropped (holes of organised inputs, non-finite points).
    std::size_t source_points = 0, source_dropped_non_finite = 0;
    double source_seconds = 0.0, total_seconds = 0.0;
    std::vector<StageRecord> stages;
    std::optional<PlanResult> grasps;  ///< when the search ran
    /// grasps.json's document (when the search ran, null otherwise) and stages.json's, as
    /// written (or as they would be, without write_outputs).
    nlohmann::json grasps_document, stages_document;
    std::string output_dir;  ///< "" without write_outputs
};

/// Runs everything in-process and writes DIR/points.pcd, DIR/config.resolved.yaml,
/// DIR/stages.json and, when the search ran, DIR/grasps.json (with provenance and per-finger
/// reachability), DIR/grasps.ply and DIR/report.png. Every file carries the run id. The files are
/// written to a private sibling folder and swapped into place as one folder at the end
/// (OutputFolder), so a failed run leaves no mixture of old and new outputs; DIR must be a folder
/// fcgrasp wrote, or new, or empty. Throws InputError naming the stage or file that failed.
RunResult run_pipeline(const PipelineConfig& config, const RunOptions& options);

}  // namespace fcgrasp
