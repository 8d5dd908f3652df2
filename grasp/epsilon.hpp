#pragma once
/// The exact Ferrari–Canny ε without the whole hull: a nearest-facet expansion in wrench space
/// (the idea of EPA, the expanding polytope algorithm of GJK penetration depth), and the cheap
/// rotation-invariant upper bounds the ranking orders grasps by.
#include <cstdint>

namespace fcgrasp::detail {

/// What the expansion did, for the benchmark and the tests.
struct InradiusOutcome {
    /// Distance from the origin to the boundary of conv(w): ε. 0 when the origin is not strictly
    /// inside; meaningless when !ok.
    double radius = 0.0;
    bool ok = false;     ///< false: numerical trouble (a flat facet, a broken horizon); use qhull
    int iterations = 0;  ///< points added after the initial simplex
    int facets = 0;      ///< facets of the final partial hull
};

/// Distance from the origin to the boundary of the convex hull of the m points w (6 doubles each),
/// computed exactly without building the hull. A partial hull Q ⊆ conv(w) grows from a simplex of
/// 7 affinely independent points; each step takes the facet of Q nearest the origin (normal n,
/// offset b) and the point s of w farthest along n. If n·s <= b (to round-off), that facet's plane
/// supports conv(w), so ε <= b; and since Q ⊆ conv(w) every other boundary point of conv(w) is at
/// least as far as Q's nearest facet, so ε >= b: ε = b. Otherwise s is added (the facets it sees
/// are replaced by its cone over their horizon), at most m times. Facets Q has while the origin is
/// still outside have b < 0 and are expanded first, so no start from an LP basis is needed.
/// `hint`, when given, is a guess of the nearest facet's normal (6 doubles, e.g. the direction of
/// circular_support_bound): it only changes the start, so the steps, never the answer.
InradiusOutcome hull_inradius_expanding(const double* w, int m, const double* hint = nullptr);

/// A rotation-invariant upper bound of ε of the inscribed cones: the support function of the four
/// CIRCULAR friction cones' wrench sets (>= that of any inscribed polygon) in directions taken
/// from the grasp itself: minus each contact's axial wrench, minus the sum of each pair. `arms`
/// are (x_i - c) / L, `normals` unit. With `descent_steps` > 0, projected descent steps on the
/// sphere follow from the best direction; every step stays a valid bound (any unit direction's
/// support value bounds ε from above).
/// `direction`, when given, receives the unit direction of the bound (6 doubles).
double circular_support_bound(const double* arms, const double* normals, double cos_theta,
                              double sin_theta, int descent_steps, double* direction = nullptr);

/// Support of one contact's CIRCULAR friction cone wrench set (unit forces f within θ of the unit
/// inward normal n, wrenches (f, a × f)) in the direction u (6 doubles, any length): max f·g over
/// the cone with g = u_f + u_τ × a, i.e. cos θ (g·n) + sin θ |g - (g·n) n|. Any 4 contacts' ε is
/// at most the largest of their supports in any unit direction.
double circular_contact_support(const double* arm, const double* normal, double cos_theta,
                                double sin_theta, const double* u);

/// A tighter and dearer upper bound of ε of any inscribed cones: the exact ε (by the expansion) of
/// the cones CIRCUMSCRIBED about the circular ones with `edges` (3 to 8) edges, whose wrench hull
/// contains that of every inscribed cone. On the grasps of a 400-point torus the median bound / ε
/// is 1.42 at 4 edges (p90 1.90). Infinity (no bound) if the expansion failed; *ok says which.
double circumscribed_cone_bound(const double* arms, const double* normals, double cos_theta,
                                double sin_theta, int edges, bool* ok = nullptr);

}  // namespace fcgrasp::detail
