#include "grasp/spanning.hpp"

#include <cmath>
#include <limits>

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

/// The exact test on all pairs (see the header).
bool pairs_test(const std::vector<Eigen::Vector3d>& vectors, double tolerance) {
    const std::size_t n = vectors.size();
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

}  // namespace

bool positively_spans(const std::vector<Eigen::Vector3d>& vectors, double tolerance) {
    const std::size_t n = vectors.size();
    if (n < 4) return false;  // fewer than 4 vectors never positively span R^3
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : vectors) mean += v.normalized();
    if (mean.norm() > 1e-9 && all_on_one_side(vectors, mean, tolerance)) return false;
    if (n <= 16) return pairs_test(vectors, tolerance);

    // Quick exact acceptance: a superset of a positively spanning set spans too, so if the
    // extreme vectors along 14 fixed directions (±axes, ±cube diagonals) span, all do.
    static const Eigen::Vector3d kDirections[7] = {{1, 0, 0},  {0, 1, 0},  {0, 0, 1}, {1, 1, 1},
                                                   {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
    std::size_t best[14];
    double score[14];
    for (int d = 0; d < 14; ++d) score[d] = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d u = vectors[i].normalized();
        for (int d = 0; d < 7; ++d) {
            const double s = u.dot(kDirections[d]);
            if (s > score[2 * d]) score[2 * d] = s, best[2 * d] = i;
            if (-s > score[2 * d + 1]) score[2 * d + 1] = -s, best[2 * d + 1] = i;
        }
    }
    std::vector<Eigen::Vector3d> extremes;
    for (int d = 0; d < 14; ++d) extremes.push_back(vectors[best[d]]);
    if (pairs_test(extremes, tolerance)) return true;
    return pairs_test(vectors, tolerance);
}

}  // namespace fcgrasp
