#include "grasp/force_closure.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/wrenches.hpp"

namespace fcgrasp {

namespace {

using namespace detail;

constexpr int kLpRows = 7;  // W λ = 0 (6 rows) and Σ λ = 1

// Rank: a pivoted Gram–Schmidt residual below this fraction of the largest wrench norm counts as 0.
constexpr double kRankRelTol = 1e-9;
// Simplex tolerances (the data are O(1): unit forces, torques scaled by 1/L). Reduced costs above
// -kCostTol count as optimal; round-off in them reaches ~1e-10 after many pivots.
constexpr double kPivotTol = 1e-12;
constexpr double kCostTol = 1e-10;
constexpr double kPhaseOneDone = 1e-13;  // sum of artificials at which phase 1 stops
constexpr double kFeasTol = 1e-10;       // phase-1 optimum above this means infeasible
// Ratios closer than this are ties (Bland's lowest index decides); a ratio below it is degenerate.
constexpr double kTieTol = 1e-15;
constexpr int kDegenerateRunLimit = 25;

void validate(const ForceClosureParams& params) {
    validate_cones(params.half_angle_deg, params.cone_edges);
}

// Rank of the 6 x m matrix whose columns are `w` by Gram–Schmidt with column pivoting (the same
// rank-revealing pivot order as a column-pivoted QR); `work` holds 6·m doubles.
int wrench_rank(const double* w, int m, double* work) {
    std::copy(w, w + kDim * m, work);
    std::array<std::array<double, kDim>, kDim> q{};
    double first = 0.0;
    int rank = 0;
    for (int step = 0; step < kDim; ++step) {
        int best = -1;
        double best_norm2 = 0.0;
        for (int j = 0; j < m; ++j) {
            const double* c = work + kDim * j;
            double s = 0.0;
            for (int d = 0; d < kDim; ++d) s += c[d] * c[d];
            if (s > best_norm2) {
                best_norm2 = s;
                best = j;
            }
        }
        const double norm = std::sqrt(best_norm2);
        if (step == 0) first = norm;
        if (best < 0 || !(norm > kRankRelTol * first)) break;
        std::array<double, kDim>& qs = q[step];
        const double* c = work + kDim * best;
        for (int d = 0; d < kDim; ++d) qs[d] = c[d];
        // Second orthogonalization pass against earlier directions keeps q orthonormal to
        // working precision, so later residual norms stay meaningful near the threshold.
        for (int p = 0; p < step; ++p) {
            double dot = 0.0;
            for (int d = 0; d < kDim; ++d) dot += q[p][d] * qs[d];
            for (int d = 0; d < kDim; ++d) qs[d] -= dot * q[p][d];
        }
        double qn = 0.0;
        for (int d = 0; d < kDim; ++d) qn += qs[d] * qs[d];
        qn = std::sqrt(qn);
        if (!(qn > 0.0)) break;
        for (int d = 0; d < kDim; ++d) qs[d] /= qn;
        ++rank;
        for (int j = 0; j < m; ++j) {
            double* cj = work + kDim * j;
            double dot = 0.0;
            for (int d = 0; d < kDim; ++d) dot += qs[d] * cj[d];
            for (int d = 0; d < kDim; ++d) cj[d] -= dot * qs[d];
        }
    }
    return rank;
}

// Dense simplex tableau for
//     max τ  s.t.  W μ + τ w̄ = 0,  Σ μ + τ = 1,  μ >= 0,  τ = τ⁺ - τ⁻ free,
// which is the margin LP with λ = μ + t·1, τ = m·t and w̄ = W 1 / m (the substitution keeps the
// τ column as well scaled as the wrenches). Columns: μ_0..μ_{m-1}, τ⁺, τ⁻, 7 artificials, rhs;
// row 7 holds the reduced costs and, in the rhs column, minus the objective.
class MarginLp {
  public:
    MarginLp(const double* w, int m, double* storage)
        : w_(w), m_(m), cols_(m + 2 + kLpRows + 1), rhs_(cols_ - 1), t_(storage) {
        std::fill(t_, t_ + (kLpRows + 1) * cols_, 0.0);
        for (int d = 0; d < kDim; ++d) {
            double* row = t_ + d * cols_;
            double mean = 0.0;
            for (int j = 0; j < m; ++j) {
                row[j] = w[kDim * j + d];
                mean += row[j];
            }
            mean /= m;
            mean_[d] = mean;
            row[m] = mean;
            row[m + 1] = -mean;
        }
        double* sum_row = t_ + kDim * cols_;
        for (int j = 0; j < m; ++j) sum_row[j] = 1.0;
        sum_row[m] = 1.0;
        sum_row[m + 1] = -1.0;
        sum_row[rhs_] = 1.0;
        for (int r = 0; r < kLpRows; ++r) {
            at(r, first_artificial() + r) = 1.0;
            basis_[r] = first_artificial() + r;
        }
    }

    /// λ_j = μ_j + t of the final basis (the equilibrium's weight of wrench j), after solve().
    void weights(double t, double* lambda) const {
        for (int j = 0; j < m_; ++j) lambda[j] = t;
        for (int r = 0; r < kLpRows; ++r)
            if (basis_[r] < m_) lambda[basis_[r]] += t_[r * cols_ + rhs_];
    }

    /// The optimum t* (= τ*/m), or -inf when no λ satisfies W λ = 0, Σ λ = 1.
    double solve() {
        // Phase 1: minimize the sum of the artificials.
        double* cost = t_ + kLpRows * cols_;
        for (int c = 0; c < cols_; ++c) {
            double s = 0.0;
            if (c < first_artificial() || c == rhs_) {
                for (int r = 0; r < kLpRows; ++r) s -= at(r, c);
            }
            cost[c] = s;
        }
        if (!iterate(cols_ - 1, true)) return -std::numeric_limits<double>::infinity();
        if (-cost[rhs_] > kFeasTol) return -std::numeric_limits<double>::infinity();
        drive_out_artificials();

        // Phase 2: minimize -τ⁺ + τ⁻ with artificials barred from entering.
        std::fill(cost, cost + cols_, 0.0);
        cost[m_] = -1.0;
        cost[m_ + 1] = 1.0;
        for (int r = 0; r < kLpRows; ++r) {
            const double cb = cost_of(basis_[r]);
            if (cb == 0.0) continue;
            const double* row = t_ + r * cols_;
            for (int c = 0; c < cols_; ++c) cost[c] -= cb * row[c];
        }
        iterate(first_artificial(), false);
        return refined_tau(cost[rhs_]) / m_;
    }

  private:
    // τ of the final basis solved afresh from the original columns: the tableau value carries the
    // round-off of every pivot, the 7 x 7 solve only its own.
    double refined_tau(double tableau_tau) const {
        Eigen::Matrix<double, kLpRows, kLpRows> basis;
        for (int k = 0; k < kLpRows; ++k) {
            const int c = basis_[k];
            Eigen::Matrix<double, kLpRows, 1> column = Eigen::Matrix<double, kLpRows, 1>::Zero();
            if (c < m_) {
                for (int d = 0; d < kDim; ++d) column[d] = w_[kDim * c + d];
                column[kDim] = 1.0;
            } else if (c < m_ + 2) {
                const double sign = c == m_ ? 1.0 : -1.0;
                for (int d = 0; d < kDim; ++d) column[d] = sign * mean_[d];
                column[kDim] = sign;
            } else {
                column[c - first_artificial()] = 1.0;
            }
            basis.col(k) = column;
        }
        const Eigen::FullPivLU<Eigen::Matrix<double, kLpRows, kLpRows>> lu(basis);
        if (lu.rank() < kLpRows) return tableau_tau;
        const Eigen::Matrix<double, kLpRows, 1> x =
            lu.solve(Eigen::Matrix<double, kLpRows, 1>::Unit(kDim));
        double tau = 0.0;
        for (int k = 0; k < kLpRows; ++k) {
            if (basis_[k] == m_) tau += x[k];
            if (basis_[k] == m_ + 1) tau -= x[k];
        }
        return std::isfinite(tau) ? tau : tableau_tau;
    }

    int first_artificial() const { return m_ + 2; }
    double& at(int r, int c) { return t_[r * cols_ + c]; }
    double cost_of(int column) const {
        if (column == m_) return -1.0;
        if (column == m_ + 1) return 1.0;
        return 0.0;
    }

    // Dantzig's rule (most negative reduced cost) normally takes ~20 pivots here. The LP is highly
    // degenerate (six zero right-hand sides), so after a run of degenerate pivots the phase
    // switches for good to Bland's rule (lowest-index entering column, lowest-index leaving basic
    // variable among ties), which cannot cycle: the phase therefore terminates. The iteration cap
    // only guards against tolerance-induced cycling; hitting it returns false. Phase 1 stops as
    // soon as the artificials are gone, which saves a long tail of degenerate pivots.
    bool iterate(int entering_limit, bool phase_one) {
        const double* cost = t_ + kLpRows * cols_;
        const int max_iterations = 50 * (cols_ + kLpRows);
        bool bland = false;
        int degenerate_run = 0;
        for (int it = 0; it < max_iterations; ++it) {
            if (phase_one && -cost[rhs_] <= kPhaseOneDone) return true;
            int leave = -1;
            const int e = entering(entering_limit, bland, &leave);
            if (e < 0) return true;
            if (at(leave, rhs_) <= kTieTol * at(leave, e)) {
                if (++degenerate_run > kDegenerateRunLimit) bland = true;
            } else {
                degenerate_run = 0;
            }
            pivot(leave, e);
        }
        return false;
    }

    // Entering column (and its leaving row) among columns with a negative reduced cost. The LP is
    // bounded, so a candidate without a positive entry only has a round-off reduced cost: skip it.
    int entering(int limit, bool bland, int* leave) {
        const double* cost = t_ + kLpRows * cols_;
        int e = -1;
        double most = -kCostTol;
        for (int c = 0; c < limit; ++c) {
            if (!(cost[c] < most)) continue;
            const int r = leaving_row(c);
            if (r < 0) continue;
            e = c;
            *leave = r;
            if (bland) break;
            most = cost[c];
        }
        return e;
    }

    // Minimum-ratio row for column e; ties go to the lowest basic variable index (Bland).
    int leaving_row(int e) {
        int leave = -1;
        double best_ratio = 0.0;
        for (int r = 0; r < kLpRows; ++r) {
            const double a = at(r, e);
            if (a <= kPivotTol) continue;
            const double ratio = at(r, rhs_) / a;
            if (leave < 0 || ratio < best_ratio - kTieTol ||
                (ratio <= best_ratio + kTieTol && basis_[r] < basis_[leave])) {
                leave = r;
                best_ratio = ratio;
            }
        }
        return leave;
    }

    void pivot(int r, int e) {
        double* prow = t_ + r * cols_;
        const double inv = 1.0 / prow[e];
        for (int c = 0; c < cols_; ++c) prow[c] *= inv;
        prow[e] = 1.0;
        for (int k = 0; k <= kLpRows; ++k) {
            if (k == r) continue;
            double* row = t_ + k * cols_;
            const double f = row[e];
            if (f == 0.0) continue;
            for (int c = 0; c < cols_; ++c) row[c] -= f * prow[c];
            row[e] = 0.0;
            // Round-off must not make a basic value negative: it would corrupt later ratio tests.
            if (k < kLpRows && row[rhs_] < 0.0) row[rhs_] = 0.0;
        }
        basis_[r] = e;
    }

    // Artificials still basic after phase 1 sit at level 0; pivot them out on the largest entry of
    // their row so phase 2 cannot raise them. A row without such an entry is redundant and stays.
    void drive_out_artificials() {
        for (int r = 0; r < kLpRows; ++r) {
            if (basis_[r] < first_artificial()) continue;
            int best = -1;
            double best_abs = kPivotTol;
            for (int c = 0; c < first_artificial(); ++c) {
                const double a = std::abs(at(r, c));
                if (a > best_abs) {
                    best_abs = a;
                    best = c;
                }
            }
            if (best >= 0) {
                at(r, rhs_) = 0.0;
                pivot(r, best);
            }
        }
    }

    const double* w_;
    std::array<double, kDim> mean_{};
    int m_;
    int cols_;
    int rhs_;
    double* t_;
    std::array<int, kLpRows> basis_{};
};

}  // namespace

WrenchFrame WrenchFrame::of(const SurfacePoints& points) {
    WrenchFrame frame;
    if (points.positions.empty()) return frame;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : points.positions) sum += p;
    frame.center = sum / static_cast<double>(points.positions.size());
    double max_dist = 0.0;
    for (const Eigen::Vector3d& p : points.positions) {
        max_dist = std::max(max_dist, (p - frame.center).norm());
    }
    frame.length = max_dist > 0.0 ? max_dist : 1.0;
    return frame;
}

ForceClosureResult test_force_closure(const std::array<Eigen::Vector3d, 4>& positions,
                                      const std::array<Eigen::Vector3d, 4>& normals,
                                      const WrenchFrame& frame, const ForceClosureParams& params) {
    validate(params);
    const int m = kContacts * params.cone_edges;
    const int lp_cols = m + 2 + kLpRows + 1;
    const std::size_t wrench_size = static_cast<std::size_t>(kDim) * m;
    Scratch scratch(2 * wrench_size + static_cast<std::size_t>(kLpRows + 1) * lp_cols);
    double* wrenches = scratch.data();
    double* work = wrenches + wrench_size;

    build_wrenches(positions, normals, frame, params.half_angle_deg, params.cone_edges, wrenches);

    ForceClosureResult result;
    result.rank = wrench_rank(wrenches, m, work);
    MarginLp lp(wrenches, m, work + wrench_size);
    result.margin = lp.solve();
    result.force_closure = result.rank == kDim && result.margin > params.tolerance;
    if (result.force_closure) {
        // The equilibrium: each contact's force is its edges' forces weighted by λ.
        std::vector<double> lambda(static_cast<std::size_t>(m));
        lp.weights(result.margin, lambda.data());
        double total = 0.0;
        for (int i = 0; i < kContacts; ++i) {
            Eigen::Vector3d f = Eigen::Vector3d::Zero();
            for (int k = 0; k < params.cone_edges; ++k) {
                const int j = i * params.cone_edges + k;
                const double* w = wrenches + kDim * j;
                f += std::max(lambda[j], 0.0) * Eigen::Vector3d(w[0], w[1], w[2]);
            }
            result.forces[i] = f;
            total += f.norm();
        }
        if (total > 0.0)
            for (Eigen::Vector3d& f : result.forces) f /= total;
    }
    return result;
}

}  // namespace fcgrasp
