#pragma once
/// Whether a 4-finger grasp admits a concurrent equilibrium (the class the paper's search finds,
/// Proposition 1), decided exactly for the inscribed cones of the exact test; grasps found by the
/// random baseline or moved by refinement may have none (pencil or regulus equilibria only).
#include <Eigen/Core>
#include <array>
#include <optional>

namespace fcgrasp {

/// A point x with x - p_i in the double cone ±C_i of every contact (C_i the inscribed cone with
/// `cone_edges` edges about the inward normal, half angle θ) and forces f_i = σ_i α_i (x - p_i),
/// α_i > 0, with Σ f_i = 0, each σ_i (x - p_i) inside C_i; std::nullopt if there is none.
///
/// The linear programme of ../shared/notes/beyond-concurrent.md §1a: with signs σ and s fixed,
/// x - p_i = Σ_j σ_j α_j (p_j - p_i) / D with D = Σ σ_j α_j, s·D > 0, and every cone facet h
/// gives s σ_i Σ_j σ_j α_j h·(p_j - p_i) >= t. Normalised by Σ α = 1 this is a matrix game (max
/// over α in the simplex of the least row), solved exactly by the simplex method on its dual;
/// a concurrent equilibrium exists iff some of the 32 sign patterns has a positive value.
/// Torque balance holds for any concurrent forces in equilibrium, so it needs no row.
std::optional<Eigen::Vector3d> concurrency_point(const std::array<Eigen::Vector3d, 4>& positions,
                                                 const std::array<Eigen::Vector3d, 4>& normals,
                                                 double half_angle_deg, int cone_edges);

/// Whether x is a concurrency point of the grasp under the same cones (the check of a point
/// found elsewhere, e.g. the search's certificate): the directions σ_i (x - p_i) inside C_i for
/// some signs, with strictly positive coefficients balancing them.
bool is_concurrency_point(const std::array<Eigen::Vector3d, 4>& positions,
                          const std::array<Eigen::Vector3d, 4>& normals, double half_angle_deg,
                          int cone_edges, const Eigen::Vector3d& x);

}  // namespace fcgrasp
