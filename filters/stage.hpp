#pragma once
/// The base of every stage (the pattern of PCL's filters): a public, non-virtual run() that checks
/// the input and applies the output over the stage's own compute() hook.
///
/// A stage S derives from Stage<S> and provides
///   - `using Params = ...;` with documented, validated fields,
///   - `static constexpr const char* kName`,
///   - `StageContract contract() const` (from its parameters),
///   - `StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const`,
///     which returns a selection of `in`'s points (selecting stages) or new data.
#include "geometry/cloud.hpp"

namespace fcgrasp {

/// Throws InputError(stage, ...) unless `in` has at least one point and every per-point array
/// is empty or of size() entries.
void check_stage_input(const char* stage, const Cloud& in);

template <class Derived>
class Stage {
  public:
    /// Runs the stage in place: the runner's entry, which compacts a selection without copying.
    void run_in_place(Cloud& cloud, PipelineContext& context, StageReport& report) const {
        check_stage_input(Derived::kName, cloud);
        apply_stage_output(cloud, self().compute(cloud, context, report));
    }
    /// The cloud after the stage, for one-off use and tests (copies `in`).
    Cloud run(const Cloud& in, PipelineContext& context, StageReport& report) const {
        Cloud out = in;
        run_in_place(out, context, report);
        return out;
    }
    /// The same with a fresh context.
    Cloud run(const Cloud& in, StageReport& report) const {
        PipelineContext context;
        return run(in, context, report);
    }

  private:
    const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace fcgrasp
