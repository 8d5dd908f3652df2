#pragma once
/// The pipeline's YAML configuration: a source, an ordered list of stages, the grasp search and
/// the output folder.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "geometry/cloud.hpp"
#include "grasp/planner.hpp"
#include "hand/hand.hpp"
#include "pipeline/registry.hpp"

namespace fcgrasp {

/// A loaded, validated configuration. Relative paths are resolved against the config's folder.
struct PipelineConfig {
    std::string path;      ///< the config file ("" when built from a string)
    std::string base_dir;  ///< folder relative paths resolve against
    YAML::Node source;     ///< the source map, paths resolved
    std::vector<std::unique_ptr<PipelineStage>> stages;  ///< built and validated, in order
    PlanParams grasp;                                    ///< from `grasp:` (defaults when absent)
    /// `hand:` (issue 27), or `--hand`: the hand whose feasibility the run checks, if any.
    std::optional<hand::HandSpec> hand;
    std::string output_dir = "out";
    /// `output.empty_result`: when a stage removes every point, "error" (exit 2 naming the stage)
    /// or "reason" (exit 0, no grasp, the stage's message as the reason; what the default
    /// pipelines of `fcgrasp run FILE` use, since their parameters were guessed).
    bool empty_result_is_reason = false;
    /// One line on where the config came from (a default pipeline's kind and why), written as a
    /// comment at the top of config.resolved.yaml; "" for a user's config.
    std::string note;
    /// The whole configuration with every default filled in (config.resolved.yaml).
    YAML::Node resolved;
};

/// Loads `path`, applies `--set KEY=VALUE` overrides (KEY like grasp.half_angle_deg,
/// stages.voxel_downsample.leaf_size, stages.2.leaf_size or source.count; VALUE is YAML), builds
/// every stage and checks the stages' contracts against the source. Throws InputError naming the
/// file, key or stage for anything wrong, before any data is read.
PipelineConfig load_pipeline_config(const std::string& path,
                                    const std::vector<std::string>& overrides = {});

/// The same from YAML text (tests); relative paths resolve against `base_dir`.
PipelineConfig parse_pipeline_config(const std::string& yaml_text, const std::string& base_dir,
                                     const std::vector<std::string>& overrides = {},
                                     const std::string& subject = "config");

/// The `grasp:` map of a config as PlanParams, with the defaults of a config (time_budget_s:
/// auto) for absent keys; `grasp` may be null. Throws InputError("grasp.KEY", ...) as a config
/// does.
PlanParams parse_grasp_params(const YAML::Node& grasp);
/// Every `grasp:` key with its value in `params` (config.resolved.yaml's `grasp:`).
YAML::Node resolved_grasp_params(const PlanParams& params);

/// A hand given by one word (`--hand`, `hand: NAME`): a shipped hand's name (allegro_right) or a
/// URDF's path (relative to `base`), whose tips are then its four leaf links. Throws
/// InputError(subject, ...) when it is neither.
hand::HandSpec hand_spec(const std::string& value, const std::string& base,
                         const std::string& subject);
/// Sets the config's hand (`--hand`), in its resolved form too.
void set_hand(PipelineConfig& config, const hand::HandSpec& spec);

/// Removes every stage called `name` from the config and from its resolved form (e.g.
/// `fcgrasp run --no-complete` drops complete_symmetry); returns how many were removed.
std::size_t drop_stage(PipelineConfig& config, const std::string& name);

/// Fields the configured source provides (kFieldNormals, kFieldSensors, ...), from the files'
/// headers. Throws InputError(path, ...) for a bad header.
std::uint32_t source_fields(const YAML::Node& source);

/// Checks one stage's contract against the cloud fields and context items so far and updates
/// them with what the stage makes and adds. Throws InputError(stage, "needs ...") naming what is
/// missing.
void check_contract(const StageContract& contract, const std::string& stage, std::uint32_t& fields,
                    std::uint32_t& context);

}  // namespace fcgrasp
