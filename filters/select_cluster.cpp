#include "filters/select_cluster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "filters/convex_parts.hpp"
#include "filters/euclidean_clusters.hpp"
#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
ClusterPick cluster_pick_from_name(const std::string& name) {
    if (name == "largest") return ClusterPick::kLargest;
    if (name == "nearest") return ClusterPick::kNearest;
    throw InputError(SelectCluster::kName, "pick = '" + name + "' must be largest or nearest");
}

const char* cluster_pick_name(ClusterPick pick) {
    return pick == ClusterPick::kNearest ? "nearest" : "largest";
}

void SelectClusterParams::validate() const {
    if (!std::isfinite(tolerance) || !(tolerance > 0.0)) {
        throw InputError(SelectCluster::kName,
                         "tolerance = " + number_text(tolerance) + " must be finite and > 0");
    }
    if (pick != ClusterPick::kLargest && pick != ClusterPick::kNearest) {
        throw InputError(SelectCluster::kName, "pick = " + std::to_string(static_cast<int>(pick)) +
                                                   " must be largest or nearest");
    }
    const Eigen::Vector3d p(point[0], point[1], point[2]);
    if (!p.allFinite()) {
        throw InputError(SelectCluster::kName, "point = " + vector_text(p) + " must be finite");
    }
    if (min_size < 1) {
        throw InputError(SelectCluster::kName,
                         "min_size = " + std::to_string(min_size) + " must be >= 1");
    }
}

StageContract SelectCluster::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

SelectCluster::SelectCluster(const Params& p) : params_(p) { params_.validate(); }

StageOutput SelectCluster::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    const std::size_t n = in.size();
    const EuclideanClusters clusters = euclidean_clusters(in.positions, params_.tolerance, kName);
    const std::vector<std::uint32_t>& cluster_of_point = clusters.cluster_of_point;
    const std::vector<std::size_t>& sizes = clusters.sizes;
    std::vector<double> nearest_sq(sizes.size(), std::numeric_limits<double>::infinity());
    const Eigen::Vector3d target(params_.point[0], params_.point[1], params_.point[2]);
    if (params_.pick == ClusterPick::kNearest)
        for (std::size_t j = 0; j < n; ++j)
            nearest_sq[cluster_of_point[j]] =
                std::min(nearest_sq[cluster_of_point[j]],
                         (in.positions[j].cast<double>() - target).squaredNorm());

    const std::size_t min_size = static_cast<std::size_t>(params_.min_size);
    std::size_t small = 0;
    constexpr std::uint32_t kNone = 0xffffffffu;
    std::uint32_t chosen = kNone;
    double best_score = -std::numeric_limits<double>::infinity();
    // In order of lowest index, so a strict '>' breaks ties by lowest index.
    for (std::uint32_t cluster = 0; cluster < sizes.size(); ++cluster) {
        if (sizes[cluster] < min_size) {
            ++small;
            continue;
        }
        const double score = params_.pick == ClusterPick::kNearest
                                 ? -nearest_sq[cluster]
                                 : static_cast<double>(sizes[cluster]);
        if (score > best_score) {
            best_score = score;
            chosen = cluster;
        }
    }
    report.add("clusters", static_cast<double>(sizes.size() - small));
    report.add("small_clusters_ignored", static_cast<double>(small));
    require_points_left(kName, chosen == kNone ? 0 : sizes[chosen], in.size(),
                        "no cluster has min_size = " + std::to_string(params_.min_size) +
                            " points at tolerance = " + number_text(params_.tolerance) +
                            " m; raise tolerance or lower min_size");
    std::vector<std::uint32_t> keep;
    keep.reserve(sizes[chosen]);
    for (std::size_t j = 0; j < n; ++j) {
        if (cluster_of_point[j] == chosen) keep.push_back(static_cast<std::uint32_t>(j));
    }
    report.add("kept_cluster_size", static_cast<double>(keep.size()));
    if (params_.warn_touching && keep.size() >= 100) {
        std::vector<Eigen::Vector3f> kept;
        kept.reserve(keep.size());
        for (const std::uint32_t j : keep) kept.push_back(in.positions[j]);
        const Eigen::Vector3d viewpoint =
            in.has_sensors() ? in.sensors.front().origin() : Eigen::Vector3d::Zero();
        std::vector<double> large;
        for (const double share : convex_part_shares(kept, viewpoint))
            if (share >= kTouchingShare) large.push_back(share);
        report.add("convex_parts", static_cast<double>(large.size()));
        if (large.size() >= 2) {
            std::string listed;
            for (const double share : large)
                listed += (listed.empty() ? "" : ", ") +
                          std::to_string(static_cast<int>(std::lround(100.0 * share))) + "%";
            report.note("warning",
                        "the kept cluster (" + std::to_string(keep.size()) +
                            " points) falls apart into " + std::to_string(large.size()) +
                            " large locally convex parts (" + listed +
                            " of its surface) joined at concave creases: it may be several objects "
                            "touching; isolate one (crop_box, or pick: nearest with a point "
                            "on it, or a smaller tolerance)");
        }
    }
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
