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

namespace fcgrasp {

namespace {

constexpr int kDim = 6;
constexpr int kContacts = 4;
constexpr double kPi = 3.14159265358979323846;

// The wrench construction below must stay identical to the one in force_closure.cpp (same tangent
// choice, same edge phases) so ε and the exact test describe the same linearized cones.

class Scratch {
  public:
    explicit Scratch(std::size_t n) {
        if (n > inline_.size()) {
            heap_.resize(n);
            data_ = heap_.data();
        } else {
            data_ = inline_.data();
        }
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    double* data() { return data_; }

  private:
    std::array<double, 1024> inline_;
    std::vector<double> heap_;
    double* data_ = nullptr;
};

std::string format_value(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

void validate(const QualityParams& params) {
    if (!(params.half_angle_deg > 0.0 && params.half_angle_deg < 90.0)) {
        throw InputError("half_angle_deg",
                         "= " + format_value(params.half_angle_deg) + " must be in (0, 90)");
    }
    if (params.cone_edges < 3) {
        throw InputError("cone_edges", "= " + std::to_string(params.cone_edges) + " must be >= 3");
    }
}

// Tangent taken from the grasp itself so the cones are invariant under rigid motions and scaling.
Eigen::Vector3d tangent_of(const std::array<Eigen::Vector3d, 4>& positions, int i,
                           const Eigen::Vector3d& n) {
    for (int k = 1; k < kContacts; ++k) {
        const Eigen::Vector3d d = positions[(i + k) % kContacts] - positions[i];
        const Eigen::Vector3d t = d - d.dot(n) * n;
        const double tn = t.norm();
        if (tn > 0.2 * d.norm() && tn > 0.0) return t / tn;
    }
    int axis = 0;
    n.cwiseAbs().minCoeff(&axis);
    return n.cross(Eigen::Vector3d::Unit(axis)).normalized();
}

void build_wrenches(const std::array<Eigen::Vector3d, 4>& positions,
                    const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                    double half_angle_deg, int edges, double* out) {
    const double theta = half_angle_deg * kPi / 180.0;
    const double ct = std::cos(theta);
    const double st = std::sin(theta);
    if (!(frame.length > 0.0) || !std::isfinite(frame.length)) {
        throw InputError("frame", "length = " + format_value(frame.length) + " must be > 0");
    }
    const double inv_length = 1.0 / frame.length;
    for (int i = 0; i < kContacts; ++i) {
        const double nn = normals[i].norm();
        if (!(nn > 0.0) || !std::isfinite(nn)) {
            throw InputError("normals", "contact " + std::to_string(i) + " has no direction");
        }
        const Eigen::Vector3d n = normals[i] / nn;
        const Eigen::Vector3d t1 = tangent_of(positions, i, n);
        const Eigen::Vector3d t2 = n.cross(t1);
        const Eigen::Vector3d r = (positions[i] - frame.center) * inv_length;
        for (int k = 0; k < edges; ++k) {
            const double phi = 2.0 * kPi * k / edges;
            const Eigen::Vector3d f = ct * n + st * (std::cos(phi) * t1 + std::sin(phi) * t2);
            const Eigen::Vector3d tau = r.cross(f);
            double* w = out + kDim * (i * edges + k);
            w[0] = f.x();
            w[1] = f.y();
            w[2] = f.z();
            w[3] = tau.x();
            w[4] = tau.y();
            w[5] = tau.z();
        }
    }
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
