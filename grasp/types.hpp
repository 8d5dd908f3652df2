#pragma once
/// Value types shared by the search, the exact test and the ranking.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

namespace fcgrasp {

/// Sampled surface points with unit normals pointing INTO the object (metres, any fixed frame).
struct SurfacePoints {
    std::vector<Eigen::Vector3d> positions;
    std::vector<Eigen::Vector3d> normals;  ///< inward, unit length
    std::size_t size() const { return positions.size(); }
};

/// Four contact indices into SurfacePoints, in ascending order.
using ContactIndices = std::array<std::uint32_t, 4>;

}  // namespace fcgrasp
