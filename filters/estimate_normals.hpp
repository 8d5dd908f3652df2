#pragma once
/// estimate_normals: unoriented PCA normals over each point's neighbourhood.
#include "filters/stage.hpp"

namespace fcgrasp {

struct EstimateNormalsParams {
    int k = 20;           ///< neighbours per point, the point itself included, >= 3 (radius = 0)
    double radius = 0.0;  ///< neighbourhood radius, metres, >= 0; 0 = use the k nearest instead
    /// Throws InputError("estimate_normals", ...) unless k >= 3 and radius is finite and >= 0.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("k", k, "neighbours per point, >= 3 (when radius = 0)");
        v("radius", radius, "neighbourhood radius, metres; 0 = use k");
    }
};

class EstimateNormals : public Stage<EstimateNormals> {
  public:
    using Params = EstimateNormalsParams;
    static constexpr const char* kName = "estimate_normals";
    static constexpr const char* kDoc =
        "PCA normals over the k nearest neighbours or a radius (not oriented)";
    /// Needs nothing; makes normals (not inward); selects (drops the points without a normal).
    StageContract contract() const;
    explicit EstimateNormals(const Params& p);
    /// Per point, the unit eigenvector of the smallest eigenvalue of the neighbourhood
    /// covariance (the k nearest, or all within radius, query included; as
    /// pcl::NormalEstimation; an exact kd-tree, geometry/knn_tree.hpp), computed in double on
    /// all cores with the closed-form 3x3 eigen solver. Sign arbitrary
    /// (normals_inward = false), existing normals replaced. Points with fewer than 3 neighbours
    /// (radius mode) are dropped (counter "too_few_neighbors_dropped"), and so are points whose
    /// neighbourhood is collinear or coincident so that the normal is undefined (counter
    /// "degenerate_dropped"). The output is in input order. Throws InputError with fewer than k
    /// points (k mode) or if every point is dropped.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
