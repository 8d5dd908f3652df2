#include "filters/convex_parts.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <functional>
#include <map>
#include <numeric>
#include <set>

namespace fcgrasp {

namespace {

/// Supervoxels of `points` and their LCCP segmentation (the shared first steps of the shares and
/// the labels). Supervoxel normals are turned towards the origin: the viewpoint is put there.
struct ConvexSegmentation {
    pcl::SupervoxelClustering<pcl::PointXYZ> supervoxels;
    std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZ>::Ptr> clusters;
    pcl::LCCPSegmentation<pcl::PointXYZ> lccp;
    bool segmented = false;  ///< false with fewer than 2 supervoxels (one part)

    ConvexSegmentation(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& viewpoint,
                       const ConvexPartsParams& params)
        : supervoxels(static_cast<float>(params.voxel), static_cast<float>(params.seed)) {
        pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
        cloud->reserve(points.size());
        const Eigen::Vector3f o = viewpoint.cast<float>();
        for (const Eigen::Vector3f& p : points) {
            const Eigen::Vector3f q = p - o;
            cloud->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
        }
        supervoxels.setUseSingleCameraTransform(false);
        supervoxels.setInputCloud(cloud);
        supervoxels.setColorImportance(0.0f);
        supervoxels.setSpatialImportance(1.0f);
        supervoxels.setNormalImportance(4.0f);
        supervoxels.extract(clusters);
        if (clusters.size() < 2) return;
        std::multimap<std::uint32_t, std::uint32_t> adjacency;
        supervoxels.getSupervoxelAdjacency(adjacency);
        lccp.setConcavityToleranceThreshold(static_cast<float>(params.concavity_deg));
        // Measured on the LineMOD frame's merged cluster, the mug, a Kinect frame and rendered
        // boxes, cylinders, bowls and the duck: the sanity check, the smoothness check and k = 1
        // only fragment single objects further; plain local convexity separates the merged
        // objects.
        lccp.setKFactor(0);
        lccp.setInputSupervoxels(clusters, adjacency);
        lccp.segment();
        segmented = true;
    }
};

}  // namespace

std::vector<double> convex_part_shares(const std::vector<Eigen::Vector3f>& points,
                                       const Eigen::Vector3d& viewpoint,
                                       const ConvexPartsParams& params) {
    if (points.size() < 30) return {1.0};
    ConvexSegmentation s(points, viewpoint, params);
    if (!s.segmented) return {1.0};
    std::map<std::uint32_t, std::set<std::uint32_t>> parts;
    s.lccp.getSegmentToSupervoxelMap(parts);
    std::vector<std::size_t> sizes;
    for (const auto& [part, members] : parts) {
        std::size_t n = 0;
        for (const std::uint32_t sv : members) {
            const auto it = s.clusters.find(sv);
            if (it != s.clusters.end()) n += it->second->voxels_->size();
        }
        sizes.push_back(n);
    }
    // Parts are counted in supervoxel voxels (an even sampling of the surface), not points.
    const double total =
        static_cast<double>(std::accumulate(sizes.begin(), sizes.end(), std::size_t{0}));
    std::vector<double> shares;
    for (const std::size_t n : sizes)
        shares.push_back(total > 0 ? static_cast<double>(n) / total : 0.0);
    std::sort(shares.begin(), shares.end(), std::greater<>());
    return shares;
}

std::vector<std::uint32_t> convex_part_labels(const std::vector<Eigen::Vector3f>& points,
                                              const Eigen::Vector3d& viewpoint,
                                              const ConvexPartsParams& params) {
    std::vector<std::uint32_t> out(points.size(), 1);
    if (points.size() < 30) return out;
    ConvexSegmentation s(points, viewpoint, params);
    if (!s.segmented) return out;
    // The supervoxel labels of the input points, relabelled to parts.
    pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = s.supervoxels.getLabeledCloud();
    if (labelled->size() != points.size()) return out;
    s.lccp.relabelCloud(*labelled);
    std::map<std::uint32_t, std::size_t> sizes;
    for (const auto& p : *labelled)
        if (p.label != 0) ++sizes[p.label];
    std::vector<std::pair<std::size_t, std::uint32_t>> order;
    for (const auto& [label, n] : sizes) order.emplace_back(n, label);
    std::stable_sort(order.begin(), order.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::map<std::uint32_t, std::uint32_t> rank;
    for (std::size_t k = 0; k < order.size(); ++k)
        rank[order[k].second] = static_cast<std::uint32_t>(k + 1);
    for (std::size_t i = 0; i < points.size(); ++i)
        out[i] = (*labelled)[i].label == 0 ? 0 : rank[(*labelled)[i].label];
    return out;
}

}  // namespace fcgrasp
