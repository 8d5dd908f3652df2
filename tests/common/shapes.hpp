#pragma once
// Analytic test shapes with exact inward normals, shared by the grasp tests.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>

#include "grasp/numeric.hpp"
#include "grasp/types.hpp"

namespace fcgrasp::test {

/// n points uniform in the torus's angles (not by area), major radius R, minor radius r.
inline SurfacePoints torus_points(int n, std::uint32_t seed, double R = 0.1, double r = 0.05) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 2.0 * detail::kPi);
    SurfacePoints pts;
    for (int k = 0; k < n; ++k) {
        const double u = uni(rng), v = uni(rng);
        const Eigen::Vector3d c(R * std::cos(u), R * std::sin(u), 0.0);
        const Eigen::Vector3d out(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u),
                                  std::sin(v));
        pts.positions.push_back(c + r * out);
        pts.normals.push_back(-out);
    }
    return pts;
}

/// n points on an ellipsoid with semi-axes `axes` (directions uniform on the sphere).
inline SurfacePoints ellipsoid(std::uint32_t seed, int n,
                               const Eigen::Vector3d& axes = Eigen::Vector3d(0.08, 0.05, 0.04)) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> gauss;
    SurfacePoints p;
    while (static_cast<int>(p.size()) < n) {
        const Eigen::Vector3d u = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
        const Eigen::Vector3d x = axes.cwiseProduct(u);
        p.positions.push_back(x);
        p.normals.push_back(-x.cwiseQuotient(axes.cwiseProduct(axes)).normalized());
    }
    return p;
}

}  // namespace fcgrasp::test
