#pragma once
/// statistical_outlier_removal: drops points whose mean distance to their k nearest neighbours
/// is large compared with the whole cloud (the rule of pcl::StatisticalOutlierRemoval).
#include "filters/stage.hpp"

namespace fcgrasp {

struct StatisticalOutlierRemovalParams {
    int k = 20;            ///< neighbours per point (the point itself excluded), >= 1
    double std_mul = 1.0;  ///< threshold = mean + std_mul · stddev of the mean distances, >= 0
    /// Throws InputError("statistical_outlier_removal", ...) unless k >= 1 and std_mul is finite
    /// and >= 0.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("k", k, "neighbours per point, >= 1");
        v("std_mul", std_mul, "threshold = mean + std_mul x stddev of the mean distances, >= 0");
    }
};

class StatisticalOutlierRemoval : public Stage<StatisticalOutlierRemoval> {
  public:
    using Params = StatisticalOutlierRemovalParams;
    static constexpr const char* kName = "statistical_outlier_removal";
    static constexpr const char* kDoc =
        "drop points whose mean distance to their k neighbours is unusually large";
    /// Needs nothing; selects.
    StageContract contract() const;
    explicit StatisticalOutlierRemoval(const Params& p);
    /// For every point, d = mean distance (metres) to its k nearest other points; keeps the
    /// points with d <= mean(d) + std_mul · stddev(d) (sample stddev), in input order. Counters
    /// "outliers_dropped", "distance_threshold" (metres). Throws InputError with fewer than
    /// k + 1 points.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
