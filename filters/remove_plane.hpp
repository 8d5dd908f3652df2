#pragma once
/// remove_plane: finds the dominant plane by seeded RANSAC, removes its inliers and keeps the
/// plane in the pipeline context (PipelineContext::support_plane).
#include <cstdint>

#include "filters/stage.hpp"

namespace fcgrasp {

struct RemovePlaneParams {
    double distance = 0.01;     ///< inlier distance to the plane, metres, > 0
    int max_iterations = 1000;  ///< RANSAC hypotheses at most, >= 1
    std::uint64_t seed = 1;     ///< seed of the hypothesis sampler (std::mt19937_64)
    int min_inliers = 100;      ///< smallest plane that counts as found, points, >= 3
    /// Throws InputError("remove_plane", ...) unless distance > 0 (finite), max_iterations >= 1
    /// and min_inliers >= 3.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("distance", distance, "inlier distance to the plane, metres, > 0");
        v("max_iterations", max_iterations, "RANSAC hypotheses, >= 1");
        v("seed", seed, "seed of the hypothesis sampler");
        v("min_inliers", min_inliers, "smallest plane that counts as found, points, >= 3");
    }
};

class RemovePlane : public Stage<RemovePlane> {
  public:
    using Params = RemovePlaneParams;
    static constexpr const char* kName = "remove_plane";
    static constexpr const char* kDoc =
        "remove the largest plane (RANSAC), e.g. the table; keeps it for later use";
    /// Needs nothing; adds the support plane to the context (only when one is found, see
    /// compute); selects.
    StageContract contract() const;
    explicit RemovePlane(const Params& p);
    /// RANSAC over plane hypotheses through 3 sampled points (deterministic for a seed; stops
    /// early once a better plane is unlikely at 99 % confidence), each scored on the same seeded
    /// draw of at most 16384 points (all of them when fewer), then a least-squares refit on the
    /// winner's inliers among all points. If the plane has >= min_inliers points within `distance`,
    /// they are removed and stored in context.support_plane with the normal pointing toward the
    /// mean sensor position (or +z without sensors); otherwise every point is kept, the context is
    /// left as it was and "plane_found" is 0 (a legal case). The output is in input order. Counters
    /// "plane_found", "plane_inliers", "ransac_iterations". Throws InputError if the plane holds
    /// every point.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
