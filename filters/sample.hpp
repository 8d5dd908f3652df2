#pragma once
/// sample: exactly `count` points, random or farthest-point.
#include <cstdint>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

/// How sample chooses its points.
enum class SampleMethod {
    kRandom,    ///< uniformly without replacement
    kFarthest,  ///< greedy farthest-point sampling
};

/// "random" or "farthest" (the YAML spelling) to SampleMethod; throws
/// InputError("sample", "method = 'x' must be random or farthest") otherwise.
SampleMethod sample_method_from_name(const std::string& name);
/// The YAML spelling of `method`.
const char* sample_method_name(SampleMethod method);

struct SampleParams {
    int count = 1200;                             ///< points in the output, >= 1
    SampleMethod method = SampleMethod::kRandom;  ///< YAML: random | farthest
    std::uint64_t seed = 1;                       ///< seed for method = random (std::mt19937_64)
    /// With fewer than `count` points, keep them all (counter "kept_all") instead of an error;
    /// the default pipelines of `fcgrasp run FILE` set it, a user's config says what it wants.
    bool allow_fewer = false;
    /// Throws InputError("sample", ...) unless count >= 1 and method is a known value.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("count", count, "points in the output, >= 1");
        v.choice("method", method, sample_method_from_name, sample_method_name,
                 "random | farthest");
        v("seed", seed, "seed for method = random");
        v("allow_fewer", allow_fewer, "keep every point when there are fewer than count");
    }
};

class Sample : public Stage<Sample> {
  public:
    using Params = SampleParams;
    static constexpr const char* kName = "sample";
    static constexpr const char* kDoc =
        "exactly N points, uniformly at random or by farthest-point sampling";
    /// Needs nothing; method random selects, farthest makes new data (its own order).
    StageContract contract() const;
    explicit Sample(const Params& p);
    /// Exactly `count` of the points with all their fields. random: a
    /// partial Fisher–Yates shuffle with a portable bounded integer (same result on every
    /// platform for a seed), output in input order. farthest: starts at the point nearest the
    /// centroid, then repeatedly adds the point farthest from those chosen (ties: lowest index),
    /// output in selection order (every prefix is itself well spread). With fewer than `count`
    /// points: all of them when allow_fewer (counter "kept_all" = 1), else InputError.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
