#pragma once
/// radius_outlier_removal: drops points with too few neighbours within a radius (the rule of
/// pcl::RadiusOutlierRemoval).
#include "filters/stage.hpp"

namespace fcgrasp {

struct RadiusOutlierRemovalParams {
    double radius = 0.01;   ///< neighbourhood radius, metres, > 0
    int min_neighbors = 5;  ///< other points needed within radius to keep a point, >= 1
    /// Throws InputError("radius_outlier_removal", ...) unless radius > 0 (finite) and
    /// min_neighbors >= 1.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("radius", radius, "neighbourhood radius, metres, > 0");
        v("min_neighbors", min_neighbors, "other points needed within radius, >= 1");
    }
};

class RadiusOutlierRemoval : public Stage<RadiusOutlierRemoval> {
  public:
    using Params = RadiusOutlierRemovalParams;
    static constexpr const char* kName = "radius_outlier_removal";
    static constexpr const char* kDoc = "drop points with too few neighbours within a radius";
    /// Needs nothing; selects.
    StageContract contract() const;
    explicit RadiusOutlierRemoval(const Params& p);
    /// Keeps the points that have at least min_neighbors other points within radius (distance
    /// <= radius), in input order. Counter "outliers_dropped". Throws InputError if every point
    /// is an outlier.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
