#include "filters/select_cluster.hpp"

#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <cmath>
#include <limits>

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

StageContract SelectCluster::contract() { return {0, 0, kFieldOrganised}; }

SelectCluster::SelectCluster(const Params& p) : params_(p) { params_.validate(); }

Cloud SelectCluster::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    const Cloud finite = finite_copy(in, report);
    const auto xyz = to_pcl_xyz(finite.positions);
    auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>(false);
    tree->setInputCloud(xyz);
    // Minimum size 1 so that every component comes back and the ignored ones can be counted.
    std::vector<pcl::PointIndices> clusters;
    pcl::extractEuclideanClusters(*xyz, tree, static_cast<float>(params_.tolerance), clusters, 1,
                                  std::numeric_limits<unsigned int>::max());

    const std::size_t min_size = static_cast<std::size_t>(params_.min_size);
    const Eigen::Vector3d target(params_.point[0], params_.point[1], params_.point[2]);
    std::size_t small = 0;
    const pcl::PointIndices* chosen = nullptr;
    double best_score = -std::numeric_limits<double>::infinity();
    // Clusters come seeded in ascending input order, so a strict '>' breaks ties by lowest index.
    for (const pcl::PointIndices& cluster : clusters) {
        if (cluster.indices.size() < min_size) {
            ++small;
            continue;
        }
        double score = static_cast<double>(cluster.indices.size());
        if (params_.pick == ClusterPick::kNearest) {
            double nearest = std::numeric_limits<double>::infinity();
            for (const auto i : cluster.indices) {
                nearest = std::min(nearest, (finite.positions[i] - target).squaredNorm());
            }
            score = -nearest;
        }
        if (score > best_score) {
            best_score = score;
            chosen = &cluster;
        }
    }
    report.add("clusters", static_cast<double>(clusters.size() - small));
    report.add("small_clusters_ignored", static_cast<double>(small));
    require_points_left(kName, chosen ? chosen->indices.size() : 0, in.size(),
                        "no cluster has min_size = " + std::to_string(params_.min_size) +
                            " points at tolerance = " + number_text(params_.tolerance) +
                            " m; raise tolerance or lower min_size");
    std::vector<std::uint32_t> keep(chosen->indices.begin(), chosen->indices.end());
    std::sort(keep.begin(), keep.end());
    report.add("kept_cluster_size", static_cast<double>(keep.size()));
    return finite.subset(keep);
}

}  // namespace fcgrasp
