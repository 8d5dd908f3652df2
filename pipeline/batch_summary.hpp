#pragma once
/// `fcgrasp batch`: whether an item's folder already holds its result, what each item gave, and
/// the summaries of a shard (CSV and JSON) and their merge.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/batch_manifest.hpp"
#include "pipeline/config.hpp"

namespace fcgrasp {

/// "" when `folder` holds the complete result of a run of `config`: points.pcd,
/// config.resolved.yaml, stages.json and grasps.json of one run id, and grasps.json's provenance
/// equal to what a run of `config` would write now (program version, the config file's and
/// every input file's SHA-256, the resolved config with output.dir aside, since the batch picks
/// the folder). Otherwise one line on why not ("no grasps.json", "an input file changed: ...").
/// Never throws: an unreadable input is a reason too.
std::string why_not_complete(const std::string& folder, const PipelineConfig& config);

/// What one item of a batch gave.
struct BatchRecord {
    std::size_t index = 0;  ///< position in the manifest
    std::string item;       ///< its id
    std::string name;       ///< its output folder inside the batch's folder
    /// complete (its folder holds the result), failed, interrupted (stopped by a signal; its
    /// folder unchanged) or pending (not started before the stop).
    std::string status = "pending";
    bool ran = false;  ///< run by this batch; false when already complete (skipped) or pending
    std::optional<int> exit_code;        ///< of its `fcgrasp run` (0 when skipped); none if pending
    std::uint64_t points = 0;            ///< points given to the search
    std::uint64_t grasps_found = 0;      ///< distinct force-closure grasps found
    std::uint64_t grasps_written = 0;    ///< grasps in grasps.json
    std::optional<double> best_epsilon;  ///< the largest ε of the grasps written
    std::string reason;         ///< why no grasp (a complete item), or the error (a failed one)
    double seconds = 0.0;       ///< the run's own time (stages.json total_seconds)
    double wall_seconds = 0.0;  ///< this batch's time for it, process start included; 0 if skipped
    std::string run_id;         ///< of the run whose result the folder holds
};

/// Fills points, grasps, ε, reason, seconds and run id of `record` from a complete `folder`.
/// Throws InputError(file, ...) when grasps.json or stages.json is missing or malformed.
void read_batch_result(const std::string& folder, BatchRecord& record);

/// The file stem of a shard's summary: "summary" unsharded, else "summary-I-of-N".
std::string batch_summary_stem(std::optional<BatchShard> shard);

/// {"format": "fcgrasp.batch-summary/1", "manifest", "shard": {"index", "count"} or null,
///  "totals": {"items", "complete", "failed", "interrupted", "pending", "ran", "skipped"},
///  "items": [record...]}.
nlohmann::json batch_summary_json(const std::vector<BatchRecord>& records,
                                  const std::string& manifest, std::optional<BatchShard> shard);

/// One header row and one row per record (the JSON's fields; empty for none).
std::string batch_summary_csv(const std::vector<BatchRecord>& records);

/// Writes DIR/STEM.json and DIR/STEM.csv, each atomically.
void write_batch_summary(const std::string& dir, const std::string& stem,
                         const std::vector<BatchRecord>& records, const std::string& manifest,
                         std::optional<BatchShard> shard);

/// The records of a summary JSON. Throws InputError(path, ...) when it is not one.
std::vector<BatchRecord> read_batch_summary(const std::string& path);

/// What `fcgrasp batch --merge` did.
struct BatchMerge {
    std::size_t shards = 0;            ///< N of the summaries merged
    std::vector<std::size_t> missing;  ///< shards without a summary
    std::vector<BatchRecord> records;  ///< every shard's records, in manifest order
    bool all_complete() const;         ///< no shard missing, every item complete
};

/// Folds DIR/summary-I-of-N.json of I = 0..N-1 into DIR/summary.csv and DIR/summary.json.
/// `shards` picks N; 0 means the only N present (an error when several are). Throws
/// InputError(DIR, ...) when there is no summary, or an item appears in two shards.
BatchMerge merge_batch_summaries(const std::string& dir, std::size_t shards = 0);

}  // namespace fcgrasp
