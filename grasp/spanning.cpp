#include "grasp/spanning.hpp"

#include <cmath>

namespace fcgrasp {
namespace {

/// True iff all vectors lie on one closed side of the plane through the origin with normal u
/// (within tolerance scaled by |u|·|v|).
bool all_on_one_side(const std::vector<Eigen::Vector3d>& vectors, const Eigen::Vector3d& u,
                     double tolerance) {
    bool positive = false, negative = false;
    const double un = u.norm();
    for (const auto& v : vectors) {
        const double s = u.dot(v);
        const double tol = tolerance * un * v.norm();
        if (s > tol) positive = true;
        if (s < -tol) negative = true;
        if (positive && negative) return false;
    }
    return true;
}

}  // namespace

bool positively_spans(const std::vector<Eigen::Vector3d>& vectors, double tolerance) {
    const std::size_t n = vectors.size();
    if (n < 4) return false;  // fewer than 4 vectors never positively span R^3
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : vectors) mean += v.normalized();
    if (mean.norm() > 1e-9 && all_on_one_side(vectors, mean, tolerance)) return false;

    bool spans_space = false;
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            const Eigen::Vector3d u = vectors[i].cross(vectors[j]);
            if (u.norm() <= tolerance * vectors[i].norm() * vectors[j].norm()) continue;
            spans_space = true;
            if (all_on_one_side(vectors, u, tolerance)) return false;
        }
    }
    // All vectors parallel: no pair defines a plane, and a line never positively spans R^3.
    return spans_space;
}

}  // namespace fcgrasp
