#include "grasp/concurrency.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/wrenches.hpp"

namespace fcgrasp {
namespace {

using namespace detail;

// Inward facet normals h of each contact's inscribed cone (v in the cone iff h·v >= 0 for all),
// from the same edges as the exact test's.
std::vector<std::vector<Eigen::Vector3d>> cone_facets(const std::array<Eigen::Vector3d, 4>& x,
                                                      const std::array<Eigen::Vector3d, 4>& n,
                                                      double half_angle_deg, int edges) {
    std::vector<double> w(static_cast<std::size_t>(kDim) * kContacts * edges);
    WrenchFrame frame;  // forces do not depend on the torque reference
    build_wrenches(x, n, frame, half_angle_deg, edges, w.data());
    std::vector<std::vector<Eigen::Vector3d>> facets(kContacts);
    for (int i = 0; i < kContacts; ++i) {
        for (int k = 0; k < edges; ++k) {
            const double* a = &w[kDim * (i * edges + k)];
            const double* b = &w[kDim * (i * edges + (k + 1) % edges)];
            Eigen::Vector3d h =
                Eigen::Vector3d(a[0], a[1], a[2]).cross(Eigen::Vector3d(b[0], b[1], b[2]));
            if (h.dot(n[i]) < 0) h = -h;
            facets[i].push_back(h.normalized());
        }
    }
    return facets;
}

// Value of the matrix game max over α in the simplex of min_r (G α)_r, and an optimal α; G has 4
// columns. Shifted to positive entries, the game is the LP max Σ y s.t. Mᵀ y <= 1, y >= 0, whose
// optimal dual prices are the optimal α scaled by the value: a dense simplex with a slack start
// (no phase 1), Dantzig's rule and Bland's after degenerate runs.
double game_value(const std::vector<std::array<double, 4>>& g, std::array<double, 4>& alpha) {
    const int rows = static_cast<int>(g.size());
    double low = std::numeric_limits<double>::infinity();
    for (const auto& r : g)
        for (const double v : r) low = std::min(low, v);
    const double shift = 1.0 - low;  // every entry of M = G + shift is >= 1
    const int cols = rows + 4 + 1;   // y, slacks, rhs
    const int rhs = cols - 1;
    std::vector<double> t(static_cast<std::size_t>(5) * cols, 0.0);
    const auto at = [&](int r, int c) -> double& {
        return t[static_cast<std::size_t>(r) * cols + c];
    };
    std::array<int, 4> basis{};
    for (int j = 0; j < 4; ++j) {
        for (int r = 0; r < rows; ++r) at(j, r) = g[r][j] + shift;
        at(j, rows + j) = 1.0;
        at(j, rhs) = 1.0;
        basis[j] = rows + j;
    }
    for (int r = 0; r < rows; ++r) at(4, r) = 1.0;  // reduced costs of the maximisation
    bool bland = false;
    int degenerate = 0;
    for (int it = 0; it < 50 * cols; ++it) {
        int e = -1;
        double best = 1e-12;
        for (int c = 0; c < rows + 4; ++c) {
            if (at(4, c) > best) {
                e = c;
                best = at(4, c);
                if (bland) break;
            }
        }
        if (e < 0) break;
        int leave = -1;
        double ratio = 0.0;
        for (int j = 0; j < 4; ++j) {
            const double a = at(j, e);
            if (a <= 1e-12) continue;
            const double q = at(j, rhs) / a;
            if (leave < 0 || q < ratio - 1e-15 || (q <= ratio + 1e-15 && basis[j] < basis[leave])) {
                leave = j;
                ratio = q;
            }
        }
        if (leave < 0) break;  // unbounded cannot happen: M > 0
        if (ratio <= 1e-15 && ++degenerate > 20) bland = true;
        const double inv = 1.0 / at(leave, e);
        for (int c = 0; c < cols; ++c) at(leave, c) *= inv;
        for (int r = 0; r < 5; ++r) {
            if (r == leave) continue;
            const double f = at(r, e);
            if (f == 0.0) continue;
            for (int c = 0; c < cols; ++c) at(r, c) -= f * at(leave, c);
        }
        basis[leave] = e;
    }
    const double sum = -at(4, rhs);  // optimum Σ y
    if (!(sum > 0.0)) return -std::numeric_limits<double>::infinity();
    double total = 0.0;
    for (int j = 0; j < 4; ++j) {
        alpha[j] = std::max(-at(4, rows + j), 0.0);  // dual price of column j's constraint
        total += alpha[j];
    }
    if (!(total > 0.0)) return -std::numeric_limits<double>::infinity();
    for (double& a : alpha) a /= total;
    return 1.0 / sum - shift;
}

}  // namespace

std::optional<Eigen::Vector3d> concurrency_point(const std::array<Eigen::Vector3d, 4>& positions,
                                                 const std::array<Eigen::Vector3d, 4>& normals,
                                                 double half_angle_deg, int cone_edges) {
    const auto facets = cone_facets(positions, normals, half_angle_deg, cone_edges);
    double scale = 0.0;  // rows in units of the grasp's size keep the game well scaled
    for (int i = 0; i < kContacts; ++i)
        for (int j = 0; j < kContacts; ++j)
            scale = std::max(scale, (positions[j] - positions[i]).norm());
    if (!(scale > 0.0)) return std::nullopt;
    double best_value = 1e-9;  // margins below this are round-off: no strict equilibrium
    std::optional<Eigen::Vector3d> best;
    std::vector<std::array<double, 4>> g;
    // Every sign pattern: flipping all σ and s gives the same point but opposite forces (the
    // fingers would pull), so the 32 patterns are distinct.
    for (int mask = 0; mask < 16; ++mask) {
        const std::array<double, 4> sigma = {(mask & 1) ? -1.0 : 1.0, (mask & 2) ? -1.0 : 1.0,
                                             (mask & 4) ? -1.0 : 1.0, (mask & 8) ? -1.0 : 1.0};
        for (const double s : {1.0, -1.0}) {
            g.clear();
            for (int i = 0; i < kContacts; ++i)
                for (const Eigen::Vector3d& h : facets[i]) {
                    std::array<double, 4> row{};
                    for (int j = 0; j < kContacts; ++j)
                        row[j] =
                            s * sigma[i] * sigma[j] * h.dot(positions[j] - positions[i]) / scale;
                    g.push_back(row);
                }
            for (int j = 0; j < kContacts; ++j) {
                std::array<double, 4> row{};
                row[j] = 1.0;  // α_j >= t
                g.push_back(row);
            }
            g.push_back({s * sigma[0], s * sigma[1], s * sigma[2], s * sigma[3]});  // s·D >= t
            std::array<double, 4> alpha{};
            const double value = game_value(g, alpha);
            if (!(value > best_value)) continue;
            double d = 0.0;
            Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
            for (int j = 0; j < kContacts; ++j) {
                d += sigma[j] * alpha[j];
                weighted += sigma[j] * alpha[j] * positions[j];
            }
            if (!(std::abs(d) > 0.0)) continue;
            const Eigen::Vector3d x = weighted / d;
            if (!x.allFinite()) continue;
            best_value = value;
            best = x;
        }
    }
    return best;
}

bool is_concurrency_point(const std::array<Eigen::Vector3d, 4>& positions,
                          const std::array<Eigen::Vector3d, 4>& normals, double half_angle_deg,
                          int cone_edges, const Eigen::Vector3d& x) {
    const auto facets = cone_facets(positions, normals, half_angle_deg, cone_edges);
    Eigen::Matrix<double, 3, 4> directions;
    for (int i = 0; i < kContacts; ++i) {
        const Eigen::Vector3d d = x - positions[i];
        if (!(d.norm() > 0.0)) return false;
        const auto inside = [&](const Eigen::Vector3d& v) {
            for (const Eigen::Vector3d& h : facets[i])
                if (h.dot(v) < -1e-12 * v.norm()) return false;
            return true;
        };
        if (inside(d))
            directions.col(i) = d.normalized();
        else if (inside(-d))
            directions.col(i) = -d.normalized();
        else
            return false;
    }
    const Eigen::FullPivLU<Eigen::Matrix<double, 3, 4>> lu(directions);
    if (lu.rank() != 3) return false;
    const Eigen::Vector4d lambda = lu.kernel().col(0);
    const double sign = lambda[0] > 0 ? 1.0 : -1.0;
    for (int i = 0; i < kContacts; ++i)
        if (!(sign * lambda[i] > 1e-12 * lambda.cwiseAbs().maxCoeff())) return false;
    return true;
}

}  // namespace fcgrasp
