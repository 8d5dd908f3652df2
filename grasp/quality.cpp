#include "grasp/quality.hpp"

#include <libqhull_r/libqhull_r.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "grasp/epsilon.hpp"
#include "grasp/error.hpp"
#include "grasp/wrenches.hpp"

namespace fcgrasp {

namespace {

using namespace detail;

// Radii below this are the origin on the hull's boundary to round-off (the data are O(1)).
constexpr double kRoundOffRadius = 1e-12;

void validate(const QualityParams& params) {
    validate_cones(params.half_angle_deg, params.cone_edges);
}

// qhull reports precision trouble to its error stream even when it recovers; one shared
// /dev/null stream keeps it silent (glibc FILE objects are internally locked, so sharing across
// threads is safe). A null result makes qhull fall back to stderr, which is acceptable.
FILE* null_stream() {
    static FILE* const stream = std::fopen("/dev/null", "w");
    return stream;
}

// Distance from the origin to the nearest facet of conv(points), 0 unless the origin is strictly
// inside; a negative return means qhull failed.
double hull_inradius(double* points, int count, const char* options) {
    FILE* err = null_stream();
    auto qh_storage = std::make_unique<qhT>();
    qhT* qh = qh_storage.get();
    qh_zero(qh, err);
    char command[32];
    std::snprintf(command, sizeof(command), "%s", options);
    const int exit_code = qh_new_qhull(qh, kDim, count, points, False, command, nullptr, err);
    double radius = -1.0;
    if (exit_code == 0) {
        radius = std::numeric_limits<double>::infinity();
        for (facetT* facet = qh->facet_list; facet && facet->next; facet = facet->next) {
            // qhull's outward unit normals give offset = signed distance of the origin.
            if (facet->offset >= 0.0) {
                radius = 0.0;
                break;
            }
            radius = std::min(radius, -facet->offset);
        }
        if (!std::isfinite(radius)) radius = -1.0;
    }
    int curlong = 0;
    int totlong = 0;
    qh_freeqhull(qh, !qh_ALL);
    qh_memfreeshort(qh, &curlong, &totlong);
    return radius;
}

}  // namespace

namespace {

// Unit normals and arms (x - c) / L of the four contacts, 3 doubles each.
void arms_and_normals(const std::array<Eigen::Vector3d, 4>& positions,
                      const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                      double* arms, double* units) {
    if (!(frame.length > 0.0) || !std::isfinite(frame.length))
        throw InputError("frame", "length = " + format_value(frame.length) + " must be > 0");
    for (int i = 0; i < kContacts; ++i) {
        const double nn = normals[i].norm();
        if (!(nn > 0.0) || !std::isfinite(nn))
            throw InputError("normals", "contact " + std::to_string(i) + " has no direction");
        const Eigen::Vector3d a = (positions[i] - frame.center) / frame.length;
        for (int d = 0; d < 3; ++d) {
            arms[3 * i + d] = a[d];
            units[3 * i + d] = normals[i][d] / nn;
        }
    }
}

}  // namespace

double ferrari_canny_epsilon_qhull(const std::array<Eigen::Vector3d, 4>& positions,
                                   const std::array<Eigen::Vector3d, 4>& normals,
                                   const WrenchFrame& frame, const QualityParams& params,
                                   bool* joggled) {
    validate(params);
    if (joggled) *joggled = false;
    const int m = kContacts * params.cone_edges;
    Scratch scratch(static_cast<std::size_t>(kDim) * m);
    double* wrenches = scratch.data();
    // The exact LP test (same cones) settles "not strictly inside" in ~10 µs, against
    // milliseconds for a hull, and its rank check keeps input that qhull rejects away from it.
    // Grasps with the origin exactly on the hull boundary (common: e.g. an antipodal pair plus two
    // fingers on one side) have a margin of round-off size, hence the small positive tolerance;
    // their ε would be of that size too.
    ForceClosureParams closure_params;
    closure_params.half_angle_deg = params.half_angle_deg;
    closure_params.cone_edges = params.cone_edges;
    closure_params.tolerance = 1e-12;
    if (!test_force_closure(positions, normals, frame, closure_params).force_closure) return 0.0;
    build_wrenches(positions, normals, frame, params.half_angle_deg, params.cone_edges, wrenches);
    double radius = hull_inradius(wrenches, m, "qhull");
    // Joggling is the documented remedy when the exact-merge hull hits a precision error; it is
    // not exact, so callers comparing against it are told.
    if (radius < 0.0) {
        if (joggled) *joggled = true;
        radius = hull_inradius(wrenches, m, "qhull QJ");
    }
    return std::max(radius, 0.0);
}

EpsilonDetails epsilon_details(const std::array<Eigen::Vector3d, 4>& positions,
                               const std::array<Eigen::Vector3d, 4>& normals,
                               const WrenchFrame& frame, const QualityParams& params) {
    validate(params);
    const int m = kContacts * params.cone_edges;
    Scratch scratch(static_cast<std::size_t>(kDim) * m);
    build_wrenches(positions, normals, frame, params.half_angle_deg, params.cone_edges,
                   scratch.data());
    // The cheap bound's direction starts the expansion near the nearest facet.
    double arms[12], units[12], hint[kDim];
    arms_and_normals(positions, normals, frame, arms, units);
    const double theta = params.half_angle_deg * kPi / 180.0;
    circular_support_bound(arms, units, std::cos(theta), std::sin(theta), 0, hint);
    const InradiusOutcome outcome = hull_inradius_expanding(scratch.data(), m, hint);
    EpsilonDetails details;
    details.iterations = outcome.iterations;
    if (outcome.ok) {
        // A ball of round-off size is the origin on the boundary: not force closure.
        details.epsilon = outcome.radius > kRoundOffRadius ? outcome.radius : 0.0;
        return details;
    }
    details.used_qhull = true;
    details.epsilon = ferrari_canny_epsilon_qhull(positions, normals, frame, params);
    return details;
}

double ferrari_canny_epsilon(const std::array<Eigen::Vector3d, 4>& positions,
                             const std::array<Eigen::Vector3d, 4>& normals,
                             const WrenchFrame& frame, const QualityParams& params) {
    return epsilon_details(positions, normals, frame, params).epsilon;
}

double epsilon_upper_bound(const std::array<Eigen::Vector3d, 4>& positions,
                           const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                           const QualityParams& params, int descent_steps) {
    validate(params);
    double arms[12], units[12];
    arms_and_normals(positions, normals, frame, arms, units);
    const double theta = params.half_angle_deg * kPi / 180.0;
    return circular_support_bound(arms, units, std::cos(theta), std::sin(theta), descent_steps);
}

double epsilon_upper_bound_circumscribed(const std::array<Eigen::Vector3d, 4>& positions,
                                         const std::array<Eigen::Vector3d, 4>& normals,
                                         const WrenchFrame& frame, const QualityParams& params,
                                         int edges) {
    validate(params);
    if (edges < 3 || edges > 8)
        throw InputError("edges", "= " + std::to_string(edges) + " must be in 3..8");
    double arms[12], units[12];
    arms_and_normals(positions, normals, frame, arms, units);
    const double theta = params.half_angle_deg * kPi / 180.0;
    return circumscribed_cone_bound(arms, units, std::cos(theta), std::sin(theta), edges);
}

}  // namespace fcgrasp
