#include "grasp/certificate.hpp"

#include <array>
#include <cmath>

#include "grasp/numeric.hpp"

namespace fcgrasp {
namespace {

double det3(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    return a.dot(b.cross(c));
}

bool directions(const SurfacePoints& points, const ContactIndices& indices,
                const Certificate& certificate, double cos_half_angle,
                std::array<Eigen::Vector3d, 4>& v) {
    for (int i = 0; i < 4; ++i) {
        v[i] = certificate.point - points.positions[indices[i]];
        const double length = v[i].norm();
        if (!(length > 0.0)) return false;
        v[i] /= length;
        const Eigen::Vector3d& n = points.normals[indices[i]];
        if (v[i].dot(n) < 0.0) v[i] = -v[i];
        if (!(v[i].dot(n) > cos_half_angle)) return false;
    }
    return true;
}

}  // namespace

double certificate_cos_half_angle(double half_angle_deg, int cone_edges) {
    const double theta = half_angle_deg * (detail::kPi / 180.0);
    return std::cos(std::atan(std::tan(theta) * std::cos(detail::kPi / cone_edges)));
}

std::optional<Eigen::Vector4d> certificate_coefficients(const SurfacePoints& points,
                                                        const ContactIndices& indices,
                                                        const Certificate& certificate,
                                                        double cos_half_angle) {
    std::array<Eigen::Vector3d, 4> v;
    if (!directions(points, indices, certificate, cos_half_angle, v)) return std::nullopt;
    // Cofactors of [v0 v1 v2 v3]: λ0 v0 + λ1 v1 + λ2 v2 + λ3 v3 = 0 for any four vectors of R^3.
    Eigen::Vector4d lambda(det3(v[1], v[2], v[3]), -det3(v[0], v[2], v[3]), det3(v[0], v[1], v[3]),
                           -det3(v[0], v[1], v[2]));
    if (lambda[0] < 0.0) lambda = -lambda;
    if (!(lambda.minCoeff() > 1e-12)) return std::nullopt;
    lambda /= lambda.sum();

    const Eigen::Vector3d& s0 = points.positions[indices[0]];
    const Eigen::Vector3d e1 = points.positions[indices[1]] - s0;
    const Eigen::Vector3d e2 = points.positions[indices[2]] - s0;
    const Eigen::Vector3d e3 = points.positions[indices[3]] - s0;
    const double scale = e1.norm() + e2.norm() + e3.norm();
    if (!(std::abs(det3(e1, e2, e3)) > 1e-12 * scale * scale * scale)) return std::nullopt;
    return lambda;
}

bool check_certificate(const SurfacePoints& points, const ContactIndices& indices,
                       const Certificate& certificate, double cos_half_angle) {
    const auto lambda = certificate_coefficients(points, indices, certificate, cos_half_angle);
    if (!lambda) return false;
    std::array<Eigen::Vector3d, 4> v;
    directions(points, indices, certificate, cos_half_angle, v);
    Eigen::Vector3d residual = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) residual += (*lambda)[i] * v[i];
    return residual.norm() <= 1e-9;
}

}  // namespace fcgrasp
