#pragma once
/// Section III-B: do a set of vectors positively span R^3?
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace fcgrasp {

/// True iff every vector of R^3 is a non-negative combination of `vectors`, i.e. they lie in no
/// closed half-space bounded by a plane through the origin (so the origin is strictly inside
/// their convex hull, Section III-B). Exact method: the set of normals u with u·v >= 0 for all v
/// (the dual cone) is non-trivial iff either all vectors lie in one plane, or it has an extreme
/// ray, which is orthogonal to two of the vectors; so it suffices to test the planes spanned by
/// pairs of vectors (O(n^2) for spanning sets thanks to early exits, O(n^3) worst case). Two exact
/// shortcuts come first: all vectors in the half-space around their mean direction (not spanning),
/// and, for n > 16, the extreme vectors along 14 fixed directions spanning (then so do all).
/// Near-degenerate sets (a vector within `tolerance` of a separating plane) count as NOT spanning.
/// Vectors need not be unit.
bool positively_spans(const std::vector<Eigen::Vector3d>& vectors, double tolerance = 1e-12);

/// The search's 4-vector test (Section III-C): a, b, c, d positively span R^3 iff the null-space
/// coefficients λ = (det(b,c,d), -det(a,c,d), det(a,b,d), -det(a,b,c)) of [a b c d] are all
/// non-zero with one sign, since then λ0 a + λ1 b + λ2 c + λ3 d = 0 and the four span R^3.
/// `min_abs` rejects near-degenerate sets. On success writes λ normalized to sum 1 (all > 0).
/// Every enumeration method calls this one function with its arguments in ascending index order,
/// so all methods accept exactly the same 4-sets.
inline bool positively_spanning_4(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c, const Eigen::Vector3d& d,
                                  Eigen::Vector4d* lambda = nullptr, double min_abs = 1e-12) {
    const Eigen::Vector3d ab = a.cross(b);
    const double l3 = -c.dot(ab);
    if (!(std::abs(l3) > min_abs)) return false;
    const double l2 = d.dot(ab);
    if (!(l2 * l3 > 0.0) || !(std::abs(l2) > min_abs)) return false;
    const double l1 = -d.dot(a.cross(c));
    if (!(l1 * l3 > 0.0) || !(std::abs(l1) > min_abs)) return false;
    const double l0 = d.dot(b.cross(c));
    if (!(l0 * l3 > 0.0) || !(std::abs(l0) > min_abs)) return false;
    if (lambda) {
        *lambda = Eigen::Vector4d(l0, l1, l2, l3);
        *lambda /= lambda->sum();
    }
    return true;
}

}  // namespace fcgrasp
