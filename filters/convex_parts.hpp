#pragma once
/// Locally convex parts of a point cluster (LCCP: Stein, Schoeler, Papon and Wörgötter, "Object
/// Partitioning using Local Convexity", CVPR 2014, through PCL's SupervoxelClustering and
/// LCCPSegmentation). Objects touching each other meet at concave creases, while one convex
/// object's faces meet at convex edges, so a cluster made of several objects falls apart into
/// several large parts; select_cluster uses this to warn.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace fcgrasp {

struct ConvexPartsParams {
    double voxel = 0.0075;        ///< supervoxel voxel resolution, metres
    double seed = 0.03;           ///< supervoxel seed resolution, metres
    double concavity_deg = 10.0;  ///< creases more concave than this separate parts
};

/// The share of the surface of `points` (metres) in each of its locally convex parts, largest
/// first (shares of the supervoxels' voxels: an even sampling of the surface). `viewpoint` is the
/// sensor position the supervoxel normals are turned towards (the normals decide what is convex).
/// Fewer than 30 points give one part.
std::vector<double> convex_part_shares(const std::vector<Eigen::Vector3f>& points,
                                       const Eigen::Vector3d& viewpoint,
                                       const ConvexPartsParams& params = {});

/// Per point of `points`, its locally convex part (as convex_part_shares finds them): parts are
/// numbered 1, 2, ... by size, largest first; 0 for a point in no supervoxel. Fewer than 30
/// points are one part.
std::vector<std::uint32_t> convex_part_labels(const std::vector<Eigen::Vector3f>& points,
                                              const Eigen::Vector3d& viewpoint,
                                              const ConvexPartsParams& params = {});

}  // namespace fcgrasp
