#pragma once
/// Grasp quality: the Ferrari–Canny ε (L1 metric) and a cheap pre-ranking score.
#include <Eigen/Core>
#include <array>

#include "grasp/force_closure.hpp"

namespace fcgrasp {

struct QualityParams {
    double half_angle_deg = 10.0;  ///< friction cone half angle θ, (0, 90) degrees
    int cone_edges = 8;            ///< edges of the inscribed linearized cone used for ε, >= 3
};

/// Ferrari–Canny ε with the L1 (sum of normal-force magnitudes = 1) metric: the radius of the
/// largest ball about the origin inside the convex hull of the unit-force primitive wrenches (f, (x
/// - c) × f / L) of the four linearized cones. Computed exactly from the hull's facets (qhull).
/// Returns 0 when the origin is not strictly inside the hull (not force closure) or the wrenches do
/// not span R^6.
double ferrari_canny_epsilon(const std::array<Eigen::Vector3d, 4>& positions,
                             const std::array<Eigen::Vector3d, 4>& normals,
                             const WrenchFrame& frame, const QualityParams& params);

/// Cheap upper bound of ε used to pre-rank many grasps before the exact ε is computed for the
/// best ones: min over a fixed set of unit directions u in R^6 of max_j u · w_j. It is >= ε for
/// every grasp (so it never under-rates a grasp) and costs a few microseconds.
double epsilon_upper_bound(const std::array<Eigen::Vector3d, 4>& positions,
                           const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                           const QualityParams& params);

}  // namespace fcgrasp
