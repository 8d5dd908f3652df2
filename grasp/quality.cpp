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

#include "grasp/error.hpp"
#include "grasp/wrenches.hpp"

namespace fcgrasp {

namespace {

using namespace detail;

void validate(const QualityParams& params) {
    validate_cones(params.half_angle_deg, params.cone_edges);
}

// ±e_i and (±e_i ± e_j)/√2: 72 directions spread evenly enough that the bound is reasonably tight
// for ranking. Built once; function-local statics are initialised thread-safely.
const std::vector<std::array<double, kDim>>& bound_directions() {
    static const std::vector<std::array<double, kDim>> directions = [] {
        std::vector<std::array<double, kDim>> dirs;
        for (int i = 0; i < kDim; ++i) {
            for (const double s : {1.0, -1.0}) {
                std::array<double, kDim> u{};
                u[i] = s;
                dirs.push_back(u);
            }
        }
        const double h = std::sqrt(0.5);
        for (int i = 0; i < kDim; ++i) {
            for (int j = i + 1; j < kDim; ++j) {
                for (const double si : {1.0, -1.0}) {
                    for (const double sj : {1.0, -1.0}) {
                        std::array<double, kDim> u{};
                        u[i] = si * h;
                        u[j] = sj * h;
                        dirs.push_back(u);
                    }
                }
            }
        }
        return dirs;
    }();
    return directions;
}

double support_bound(const double* w, int m) {
    double bound = std::numeric_limits<double>::infinity();
    for (const std::array<double, kDim>& u : bound_directions()) {
        double best = -std::numeric_limits<double>::infinity();
        for (int j = 0; j < m; ++j) {
            const double* wj = w + kDim * j;
            double s = 0.0;
            for (int d = 0; d < kDim; ++d) s += u[d] * wj[d];
            best = std::max(best, s);
        }
        bound = std::min(bound, best);
    }
    return bound;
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

double ferrari_canny_epsilon(const std::array<Eigen::Vector3d, 4>& positions,
                             const std::array<Eigen::Vector3d, 4>& normals,
                             const WrenchFrame& frame, const QualityParams& params) {
    validate(params);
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
    // Joggling is the documented remedy when the exact-merge hull hits a precision error.
    if (radius < 0.0) radius = hull_inradius(wrenches, m, "qhull QJ");
    return std::max(radius, 0.0);
}

double epsilon_upper_bound(const std::array<Eigen::Vector3d, 4>& positions,
                           const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                           const QualityParams& params) {
    validate(params);
    const int m = kContacts * params.cone_edges;
    Scratch scratch(static_cast<std::size_t>(kDim) * m);
    build_wrenches(positions, normals, frame, params.half_angle_deg, params.cone_edges,
                   scratch.data());
    return std::max(support_bound(scratch.data(), m), 0.0);
}

}  // namespace fcgrasp
