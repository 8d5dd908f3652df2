#pragma once
/// The certificate that comes with every grasp the search counts, and its exact re-check.
#include <Eigen/Core>
#include <optional>

#include "grasp/types.hpp"

namespace fcgrasp {

/// A concurrent equilibrium (Proposition 1): the four lines of force from the contacts through
/// `point` carry forces λ_i v_i with λ_i > 0 and Σ λ_i v_i = 0, where v_i is the unit vector from
/// contact i along the line, oriented into the object (v_i · n_i >= 0). The coefficients follow
/// from the point and the contacts (certificate_coefficients), so only the point is stored.
struct Certificate {
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< the concurrency point p, metres
};

/// Edges of the inscribed polyhedral cones the search's certificates are made for by default: the
/// exact test's default ForceClosureParams::cone_edges and the planner's minimum verify_cone_edges.
inline constexpr int kCertificateConeEdges = 16;

/// cos θ' for the half angle θ' the search certifies force directions with: the largest circular
/// cone inside the polyhedral cone with `cone_edges` edges inscribed in the friction cone of half
/// angle θ, tan θ' = tan θ · cos(π / cone_edges) (the inradius of the inscribed regular polygon).
///
/// Why: the exact test (force_closure.hpp) decides with inscribed polyhedral cones whose rotation
/// about the normal depends on the grasp, so a certified force direction inside the circular cone
/// but outside the polyhedral one (near the middle of a face) can fail it by construction. A
/// direction within θ' of the normal lies inside the inscribed cone of `cone_edges` or more edges,
/// whatever its rotation. Needs θ in (0, 90) degrees and cone_edges >= 3 (as SearchParams::validate
/// checks).
double certificate_cos_half_angle(double half_angle_deg, int cone_edges = kCertificateConeEdges);

/// The null-space coefficients λ (sum 1) of the certificate's four force directions, if they are
/// all strictly positive, each direction lies strictly inside its friction cone
/// (v_i · n_i > cos θ) and the contacts are not coplanar; std::nullopt otherwise.
std::optional<Eigen::Vector4d> certificate_coefficients(const SurfacePoints& points,
                                                        const ContactIndices& indices,
                                                        const Certificate& certificate,
                                                        double cos_half_angle);

/// Re-checks a certificate from the points alone: certificate_coefficients exist and the
/// residual |Σ λ_i v_i| <= 1e-9. By the non-marginal equilibrium theorem [13] a certified grasp is
/// force closure. With cos_half_angle = certificate_cos_half_angle(θ) it re-checks the search's own
/// margin; with cos θ only the friction cone itself.
bool check_certificate(const SurfacePoints& points, const ContactIndices& indices,
                       const Certificate& certificate, double cos_half_angle);

}  // namespace fcgrasp
