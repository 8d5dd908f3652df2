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
};

class RadiusOutlierRemoval : public Stage<RadiusOutlierRemoval> {
  public:
    using Params = RadiusOutlierRemovalParams;
    static constexpr const char* kName = "radius_outlier_removal";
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
