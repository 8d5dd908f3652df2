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

/// The null-space coefficients λ (sum 1) of the certificate's four force directions, if they are
/// all strictly positive, each direction lies strictly inside its friction cone
/// (v_i · n_i > cos θ) and the contacts are not coplanar; std::nullopt otherwise.
std::optional<Eigen::Vector4d> certificate_coefficients(const SurfacePoints& points,
                                                        const ContactIndices& indices,
                                                        const Certificate& certificate,
                                                        double cos_half_angle);

/// Re-checks a certificate from the points alone: certificate_coefficients exist and the
/// residual |Σ λ_i v_i| <= 1e-9. By the non-marginal equilibrium theorem [13] a certified grasp is
/// force closure.
bool check_certificate(const SurfacePoints& points, const ContactIndices& indices,
                       const Certificate& certificate, double cos_half_angle);

}  // namespace fcgrasp
