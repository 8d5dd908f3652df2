#pragma once
/// The stage registry: builds stages from their YAML parameters and documents them
/// (`fcgrasp stages`). Every parameter is typed, documented and checked before data is touched.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "geometry/cloud.hpp"

namespace fcgrasp {

/// One documented parameter of a stage.
struct ParamDoc {
    std::string name, type, default_value, doc;
};

/// One stage: its name, what it does, its parameters and its contract.
struct StageDoc {
    std::string name, doc;
    std::vector<ParamDoc> params;
    StageContract contract;
};

/// A built stage with validated parameters.
class PipelineStage {
  public:
    virtual ~PipelineStage() = default;
    virtual const std::string& name() const = 0;
    /// What the stage needs and provides, from its parameters.
    virtual StageContract contract() const = 0;
    /// The parameters with every default filled in (for config.resolved.yaml).
    virtual YAML::Node resolved() const = 0;
    /// Runs the stage on `cloud` in place (a selection is compacted without a copy).
    virtual void run(Cloud& cloud, PipelineContext& context, StageReport& report) const = 0;
};

/// Builds stage `name` from `params` (a map, or null for all defaults). Throws InputError naming
/// the stage and key for an unknown stage (listing the known ones), an unknown key (listing the
/// stage's keys), a wrong type or an out-of-range value.
std::unique_ptr<PipelineStage> make_stage(const std::string& name, const YAML::Node& params);

/// Every registered stage, in the order of the documentation.
const std::vector<StageDoc>& stage_docs();

}  // namespace fcgrasp
