#pragma once
/// Euclidean clusters: the connected components of a cloud whose links are at most a tolerance
/// long (pcl::extractEuclideanClusters in double precision), shared by select_cluster and
/// segment_objects.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace fcgrasp {

struct EuclideanClusters {
    /// Per point, its cluster: clusters are numbered 0, 1, ... by their lowest point index.
    std::vector<std::uint32_t> cluster_of_point;
    /// Points per cluster.
    std::vector<std::size_t> sizes;
};

/// The clusters of `points` at link distance `tolerance` (metres, > 0), found on a hash grid of
/// cells tolerance/sqrt(3) with union-find over the cells: linear in the points for a bounded
/// density. Throws InputError(stage, ...) when a coordinate / tolerance exceeds 2^62.
EuclideanClusters euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance,
                                     const char* stage);

}  // namespace fcgrasp
