#pragma once
/// Grasp quality: the Ferrari–Canny ε (L1 metric) and a cheap pre-ranking score.
#include <Eigen/Core>
#include <array>

#include "grasp/force_closure.hpp"

namespace fcgrasp {

struct QualityParams {
    double half_angle_deg = 10.0;  ///< friction cone half angle θ, (0, 90) degrees
    /// Edges of the inscribed linearized cone, the same model as the exact test's (>= 3; the
    /// planner requires 16 to 64).
    int cone_edges = 16;
};

/// Ferrari–Canny ε with the L1 (sum of normal-force magnitudes = 1) metric: the radius of the
/// largest ball about the origin inside the convex hull of the unit-force primitive wrenches (f, (x
/// - c) × f / L) of the four inscribed linearized cones. Exact, by the nearest-facet expansion of
/// grasp/epsilon.hpp (tens of microseconds at 16 edges); falls back to qhull's full hull on
/// numerical trouble. Returns 0 unless the origin is strictly inside the hull (not force closure).
double ferrari_canny_epsilon(const std::array<Eigen::Vector3d, 4>& positions,
                             const std::array<Eigen::Vector3d, 4>& normals,
                             const WrenchFrame& frame, const QualityParams& params);

/// ε and how it was computed.
struct EpsilonDetails {
    double epsilon = 0.0;
    bool used_qhull = false;  ///< the expansion hit numerical trouble and qhull's hull decided
    int iterations = 0;       ///< points the expansion added after its initial simplex
};
EpsilonDetails epsilon_details(const std::array<Eigen::Vector3d, 4>& positions,
                               const std::array<Eigen::Vector3d, 4>& normals,
                               const WrenchFrame& frame, const QualityParams& params);

/// The same ε from qhull's complete hull of the wrenches (milliseconds): the oracle the tests and
/// the kernel benchmark compare the expansion with. *joggled, when given, is set if qhull needed
/// its joggled (`QJ`, not exact) fallback.
double ferrari_canny_epsilon_qhull(const std::array<Eigen::Vector3d, 4>& positions,
                                   const std::array<Eigen::Vector3d, 4>& normals,
                                   const WrenchFrame& frame, const QualityParams& params,
                                   bool* joggled = nullptr);

/// Cheap upper bound of ε (>= ε for every grasp) to order many grasps before their exact ε: the
/// support function of the circular cones in directions from the grasp itself, so it does not
/// change when the object is rotated; `descent_steps` > 0 tightens it (~0.1 µs a step).
double epsilon_upper_bound(const std::array<Eigen::Vector3d, 4>& positions,
                           const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                           const QualityParams& params, int descent_steps = 0);

/// A tighter upper bound of ε (tens of microseconds): the exact ε of the cones circumscribed about
/// the circular friction cones with `edges` (3 to 8) edges, whose hull holds every inscribed
/// cone's. Infinity when the expansion hit numerical trouble (no bound: rank by ε itself).
double epsilon_upper_bound_circumscribed(const std::array<Eigen::Vector3d, 4>& positions,
                                         const std::array<Eigen::Vector3d, 4>& normals,
                                         const WrenchFrame& frame, const QualityParams& params,
                                         int edges);

}  // namespace fcgrasp
