#pragma once
/// The independent exact force-closure test. It shares no code with the search (grasp/search.*,
/// grasp/enumeration.*, grasp/certificate.*): it linearizes each friction cone and decides whether
/// the origin lies strictly inside the convex hull of the contact wrenches by linear programming.
#include <Eigen/Core>
#include <array>

#include "grasp/types.hpp"

namespace fcgrasp {

/// Torque scaling shared by the exact test and the quality measure: torques are taken about
/// `center` (the centroid of ALL input points) and divided by `length` (the largest distance of an
/// input point from it), so forces and torques are comparable and ε is scale free.
struct WrenchFrame {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double length = 1.0;  ///< > 0, metres
    /// The frame of a whole point set (centroid, largest distance from it; 1 if all coincide).
    static WrenchFrame of(const SurfacePoints& points);
};

/// Parameters of the exact test.
struct ForceClosureParams {
    double half_angle_deg = 10.0;  ///< friction cone half angle θ, (0, 90) degrees
    int cone_edges = 16;           ///< edges of the INSCRIBED polyhedral cone, >= 3
    double tolerance = 1e-9;       ///< the LP margin must exceed this to count as strictly inside
};

/// Outcome of the exact test for one grasp.
struct ForceClosureResult {
    bool force_closure = false;
    int rank = 0;         ///< rank of the 6 x (4·edges) wrench matrix
    double margin = 0.0;  ///< LP optimum t*: max t with Wλ = 0, Σλ = 1, λ_j >= t (<= 0 if not FC)
    /// When force closure: the LP's equilibrium as contact forces (each inside its inscribed
    /// cone, Σ f = 0 and Σ (x - c) × f = 0), scaled so that Σ |f_i| = 1; zero otherwise.
    std::array<Eigen::Vector3d, 4> forces{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                          Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

/// Exact test of one 4-finger grasp (hard fingers, Coulomb friction, inscribed linearized cones):
/// force closure iff the primitive wrenches (f, (x - c) × f / L) have rank 6 and the origin is
/// strictly inside their convex hull. `positions` and `normals` (inward, unit) are the 4 contacts.
ForceClosureResult test_force_closure(const std::array<Eigen::Vector3d, 4>& positions,
                                      const std::array<Eigen::Vector3d, 4>& normals,
                                      const WrenchFrame& frame, const ForceClosureParams& params);

}  // namespace fcgrasp
