#pragma once
/// select_cluster: Euclidean clustering, keeps one cluster.
#include <array>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

/// Which cluster select_cluster keeps.
enum class ClusterPick {
    kLargest,  ///< the cluster with the most points
    kNearest,  ///< the cluster holding the point nearest to SelectClusterParams::point
};

/// "largest" or "nearest" (the YAML spelling) to ClusterPick; throws
/// InputError("select_cluster", "pick = 'x' must be largest or nearest") otherwise.
ClusterPick cluster_pick_from_name(const std::string& name);
/// The YAML spelling of `pick`.
const char* cluster_pick_name(ClusterPick pick);

struct SelectClusterParams {
    double tolerance = 0.02;  ///< link distance between cluster points, metres, > 0
    ClusterPick pick = ClusterPick::kLargest;  ///< which cluster to keep (YAML: largest | nearest)
    std::array<double, 3> point = {0.0, 0.0, 0.0};  ///< world point for pick = nearest, metres
    int min_size = 10;  ///< clusters with fewer points are ignored, >= 1
    /// Warn (stages.json and stderr) when the kept cluster falls apart into several large locally
    /// convex parts (filters/convex_parts.hpp): it is likely several objects touching.
    bool warn_touching = true;
    /// Throws InputError("select_cluster", ...) unless tolerance > 0 (finite), min_size >= 1,
    /// pick is a known value and point is finite.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("tolerance", tolerance, "link distance, metres, > 0");
        v.choice("pick", pick, cluster_pick_from_name, cluster_pick_name, "largest | nearest");
        v("point", point, "world point for pick = nearest, metres");
        v("min_size", min_size, "smallest cluster considered, >= 1");
        v("warn_touching", warn_touching,
          "warn when the kept cluster splits into several locally convex parts (objects touching)");
    }
};

class SelectCluster : public Stage<SelectCluster> {
  public:
    using Params = SelectClusterParams;
    static constexpr const char* kName = "select_cluster";
    static constexpr const char* kDoc =
        "Euclidean clustering; keep the largest cluster or the one nearest a point";
    /// Needs nothing; selects.
    StageContract contract() const;
    explicit SelectCluster(const Params& p);
    /// Splits the points into clusters (connected components with links <= tolerance,
    /// as pcl::extractEuclideanClusters, but in double precision; found on a hash grid of cells
    /// tolerance/sqrt(3) with union-find over the cells, linear in the points for a bounded
    /// density), ignores clusters smaller than min_size and keeps one:
    /// the largest (ties: the one with the lowest input index), or the one holding the point
    /// nearest to `point`. Kept points stay in input order. Counters "clusters",
    /// "small_clusters_ignored", "kept_cluster_size"; with warn_touching, "convex_parts" (parts
    /// of at least kTouchingShare of the cluster) and, when there are several, a note "warning".
    /// Throws InputError if no cluster has min_size points, or if a coordinate / tolerance exceeds
    /// 2^62.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

    /// A part of at least this share of the kept cluster counts as a possible object of its own.
    static constexpr double kTouchingShare = 0.15;

  private:
    Params params_;
};

}  // namespace fcgrasp
