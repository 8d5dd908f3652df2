#include "grasp/enumeration.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "grasp/error.hpp"
#include "grasp/numeric.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

using detail::kPi;
constexpr double kTwoPi = 2.0 * kPi;
// Angular padding of every bounding box, so that rounding never drops a vector that
// positively_spanning_4 would accept; the exact test decides afterwards.
constexpr double kPad = 1e-7;

void emit(const std::vector<Eigen::Vector3d>& v, std::uint32_t a, std::uint32_t b, std::uint32_t c,
          std::uint32_t d, std::vector<SpanningQuad>& out) {
    std::array<std::uint32_t, 4> q{a, b, c, d};
    std::sort(q.begin(), q.end());
    Eigen::Vector4d lambda;
    if (positively_spanning_4(v[q[0]], v[q[1]], v[q[2]], v[q[3]], &lambda)) {
        out.push_back({q, lambda});
    }
}

void brute_force(const std::vector<Eigen::Vector3d>& v, const std::function<bool()>* stop,
                 std::vector<SpanningQuad>& out) {
    const auto n = static_cast<std::uint32_t>(v.size());
    for (std::uint32_t a = 0; a < n; ++a)
        for (std::uint32_t b = a + 1; b < n; ++b) {
            if (stop && (*stop)()) return;
            for (std::uint32_t c = b + 1; c < n; ++c)
                for (std::uint32_t d = c + 1; d < n; ++d) emit(v, a, b, c, d, out);
        }
}

/// For i < j < k the sign of λ3 = -v_k·(v_i × v_j) is fixed, and a later v_l completes a
/// spanning 4-set only if its three dot products with the precomputed crosses share that sign.
/// The final decision is positively_spanning_4's, as for every method.
void direct(const std::vector<Eigen::Vector3d>& v, const std::function<bool()>* stop,
            EnumerationWorkspace& ws, std::vector<SpanningQuad>& out) {
    const auto n = static_cast<std::uint32_t>(v.size());
    auto& cross = ws.cross;
    cross.resize(static_cast<std::size_t>(n) * n);
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = i + 1; j < n; ++j) cross[i * n + j] = v[i].cross(v[j]);
    for (std::uint32_t i = 0; i < n; ++i) {
        for (std::uint32_t j = i + 1; j < n; ++j) {
            if (stop && (*stop)()) return;
            const Eigen::Vector3d& xij = cross[i * n + j];
            for (std::uint32_t k = j + 1; k < n; ++k) {
                const double l3 = -v[k].dot(xij);
                if (l3 == 0.0) continue;
                const Eigen::Vector3d& xik = cross[i * n + k];
                const Eigen::Vector3d& xjk = cross[j * n + k];
                for (std::uint32_t l = k + 1; l < n; ++l) {
                    if (v[l].dot(xij) * l3 <= 0.0) continue;
                    if (-v[l].dot(xik) * l3 <= 0.0) continue;
                    if (v[l].dot(xjk) * l3 <= 0.0) continue;
                    emit(v, i, j, k, l, out);
                }
            }
        }
    }
}

double azimuth(const Eigen::Vector3d& u) {
    const double a = std::atan2(u.y(), u.x());
    return a < 0.0 ? a + kTwoPi : a;
}

double wrap_pi(double a) {
    while (a > kPi) a -= kTwoPi;
    while (a <= -kPi) a += kTwoPi;
    return a;
}

/// The smallest (α, β) box containing the spherical triangle with vertices a, b, c, i.e. the
/// trihedron's trace on the unit sphere (Section III-C, Figs. 5 and 6).
struct AngleBox {
    double beta_lo, beta_hi;
    bool full_alpha;
    double alpha_lo, alpha_hi;  ///< unwrapped: alpha_lo may be < 0 or alpha_hi >= 2π (Fig. 6)
};

AngleBox triangle_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      const Eigen::Vector3d& c) {
    const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
    double z_hi = std::max({a.z(), b.z(), c.z()});
    double z_lo = std::min({a.z(), b.z(), c.z()});
    // Each edge is the minor arc of a great circle; its highest and lowest points are the
    // projections of ±e_z onto the circle's plane when they lie on the arc.
    const Eigen::Vector3d* verts[3] = {&a, &b, &c};
    for (int e = 0; e < 3; ++e) {
        const Eigen::Vector3d& p = *verts[e];
        const Eigen::Vector3d& q = *verts[(e + 1) % 3];
        Eigen::Vector3d nrm = p.cross(q);
        const double nn = nrm.norm();
        if (nn < 1e-14) continue;
        nrm /= nn;
        Eigen::Vector3d t = ez - nrm.z() * nrm;
        const double tn = t.norm();
        if (tn < 1e-14) continue;  // a horizontal great circle: z is constant along the edge
        t /= tn;
        if (p.cross(t).dot(nrm) >= 0.0 && t.cross(q).dot(nrm) >= 0.0) z_hi = std::max(z_hi, t.z());
        if (-p.cross(t).dot(nrm) >= 0.0 && -t.cross(q).dot(nrm) >= 0.0)
            z_lo = std::min(z_lo, -t.z());
    }
    // A pole inside the triangle (Section III-C's "south pole" case, and the north one) makes the
    // box span every α. Cramer's rule: e = x a + y b + z c with x, y, z >= 0.
    const double det = a.dot(b.cross(c));
    bool full_alpha = false;
    for (double sign : {1.0, -1.0}) {
        const Eigen::Vector3d pole = sign * ez;
        const double x = pole.dot(b.cross(c)) / det;
        const double y = a.dot(pole.cross(c)) / det;
        const double z = a.dot(b.cross(pole)) / det;
        if (x >= -1e-9 && y >= -1e-9 && z >= -1e-9) {
            full_alpha = true;
            if (sign > 0)
                z_hi = 1.0;
            else
                z_lo = -1.0;
        }
    }
    AngleBox box;
    box.beta_lo = std::acos(std::clamp(z_hi, -1.0, 1.0)) - kPad;
    box.beta_hi = std::acos(std::clamp(z_lo, -1.0, 1.0)) + kPad;
    box.full_alpha = full_alpha;
    box.alpha_lo = 0.0;
    box.alpha_hi = kTwoPi;
    if (!full_alpha) {
        // A vertex at a pole has no azimuth; an edge through a pole jumps by π.
        for (const auto* p : verts)
            if (std::hypot(p->x(), p->y()) < 1e-7) full_alpha = true;
        const double a0 = azimuth(a);
        const double d_ab = wrap_pi(azimuth(b) - a0);
        const double d_bc = wrap_pi(azimuth(c) - azimuth(b));
        const double d_ca = wrap_pi(a0 - azimuth(c));
        if (std::max({std::abs(d_ab), std::abs(d_bc), std::abs(d_ca)}) > kPi - 1e-7 ||
            std::abs(d_ab + d_bc + d_ca) > kPi)  // winding number ±1: a pole is enclosed
            full_alpha = true;
        // Along a minor arc that avoids the poles the azimuth is monotonic, so the triangle's
        // α range is the range swept by its edges from a's azimuth.
        box.alpha_lo = a0 + std::min({0.0, d_ab, d_ab + d_bc}) - kPad;
        box.alpha_hi = a0 + std::max({0.0, d_ab, d_ab + d_bc}) + kPad;
        box.full_alpha = full_alpha;
    }
    return box;
}

/// A 2-level range tree (a merge-sort tree) over positions 0..n-1 of the (β, α)-sorted vectors:
/// positions are β order, each node keeps its positions sorted by α.
class RangeTree {
  public:
    RangeTree(const std::vector<double>& alpha_by_pos, std::vector<std::uint32_t>& storage)
        : alpha_(alpha_by_pos),
          n_(static_cast<std::uint32_t>(alpha_by_pos.size())),
          tree_(storage) {
        levels_ = 1;
        while ((1u << (levels_ - 1)) < n_) ++levels_;
        tree_.resize(static_cast<std::size_t>(levels_) * n_);
        // Level 0 is the whole range sorted by α; level L holds blocks of n / 2^L.
        for (int level = levels_ - 1; level >= 0; --level) {
            const std::uint32_t width = 1u << (levels_ - 1 - level);
            std::uint32_t* row = tree_.data() + static_cast<std::size_t>(level) * n_;
            if (level == levels_ - 1) {
                std::iota(row, row + n_, 0u);
                continue;
            }
            const std::uint32_t* below = row + n_;
            for (std::uint32_t start = 0; start < n_; start += width) {
                const std::uint32_t mid = std::min(start + width / 2, n_);
                const std::uint32_t end = std::min(start + width, n_);
                std::merge(below + start, below + mid, below + mid, below + end, row + start,
                           [&](std::uint32_t x, std::uint32_t y) { return alpha_[x] < alpha_[y]; });
            }
        }
    }

    /// Appends the positions in [lo, hi) whose α lies in [a_lo, a_hi].
    void query(std::uint32_t lo, std::uint32_t hi, double a_lo, double a_hi,
               std::vector<std::uint32_t>& out) const {
        if (lo < hi) query(0, 0, lo, hi, a_lo, a_hi, out);
    }

  private:
    void query(int level, std::uint32_t start, std::uint32_t lo, std::uint32_t hi, double a_lo,
               double a_hi, std::vector<std::uint32_t>& out) const {
        const std::uint32_t width = 1u << (levels_ - 1 - level);
        const std::uint32_t end = std::min(start + width, n_);
        if (hi <= start || end <= lo) return;
        if (lo <= start && end <= hi) {
            const std::uint32_t* row = tree_.data() + static_cast<std::size_t>(level) * n_;
            const auto cmp_lo = [&](std::uint32_t x, double a) { return alpha_[x] < a; };
            const std::uint32_t* first = std::lower_bound(row + start, row + end, a_lo, cmp_lo);
            for (const std::uint32_t* p = first; p != row + end && alpha_[*p] <= a_hi; ++p)
                out.push_back(*p);
            return;
        }
        query(level + 1, start, lo, hi, a_lo, a_hi, out);
        query(level + 1, start + width / 2, lo, hi, a_lo, a_hi, out);
    }

    const std::vector<double>& alpha_;
    std::uint32_t n_;
    int levels_ = 1;
    std::vector<std::uint32_t>& tree_;
};

void range_search(const std::vector<Eigen::Vector3d>& v, const std::function<bool()>* stop,
                  EnumerationWorkspace& ws, std::vector<SpanningQuad>& out) {
    const auto n = static_cast<std::uint32_t>(v.size());
    // Section III-C's total order: by β, then by α (then by index, to break exact ties).
    auto& alpha_raw = ws.alpha_raw;
    auto& beta_raw = ws.beta_raw;
    alpha_raw.resize(n);
    beta_raw.resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        alpha_raw[i] = azimuth(v[i]);
        beta_raw[i] = std::acos(std::clamp(v[i].z(), -1.0, 1.0));
    }
    auto& order = ws.order;
    order.resize(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
        if (beta_raw[x] != beta_raw[y]) return beta_raw[x] < beta_raw[y];
        if (alpha_raw[x] != alpha_raw[y]) return alpha_raw[x] < alpha_raw[y];
        return x < y;
    });
    auto& alpha = ws.alpha;
    auto& beta = ws.beta;
    alpha.resize(n);
    beta.resize(n);
    for (std::uint32_t p = 0; p < n; ++p) {
        alpha[p] = alpha_raw[order[p]];
        beta[p] = beta_raw[order[p]];
    }
    const RangeTree tree(alpha, ws.tree);
    auto& found = ws.candidates;

    for (std::uint32_t i = 0; i < n; ++i) {
        const Eigen::Vector3d ni = -v[order[i]];
        for (std::uint32_t j = i + 1; j < n; ++j) {
            if (stop && (*stop)()) return;
            const Eigen::Vector3d nj = -v[order[j]];
            for (std::uint32_t k = j + 1; k + 1 < n; ++k) {
                const Eigen::Vector3d nk = -v[order[k]];
                // The fourth vector lies strictly inside the trihedron of the inverses.
                if (std::abs(ni.dot(nj.cross(nk))) < 1e-14) continue;
                const AngleBox box = triangle_box(ni, nj, nk);
                // Clip to vectors after the third one in the order.
                const auto lo = static_cast<std::uint32_t>(
                    std::lower_bound(beta.begin() + k + 1, beta.end(), box.beta_lo) - beta.begin());
                const auto hi = static_cast<std::uint32_t>(
                    std::upper_bound(beta.begin() + lo, beta.end(), box.beta_hi) - beta.begin());
                if (lo >= hi) continue;
                found.clear();
                if (box.full_alpha) {
                    for (std::uint32_t p = lo; p < hi; ++p) found.push_back(p);
                } else {
                    // Two boxes when the triangle crosses α = 0 = 2π (Fig. 6).
                    tree.query(lo, hi, std::max(box.alpha_lo, 0.0), std::min(box.alpha_hi, kTwoPi),
                               found);
                    if (box.alpha_lo < 0.0)
                        tree.query(lo, hi, box.alpha_lo + kTwoPi, kTwoPi, found);
                    if (box.alpha_hi > kTwoPi)
                        tree.query(lo, hi, 0.0, box.alpha_hi - kTwoPi, found);
                }
                for (const std::uint32_t l : found)
                    emit(v, order[i], order[j], order[k], order[l], out);
            }
        }
    }
}

}  // namespace

const char* to_string(EnumerationMethod method) {
    switch (method) {
        case EnumerationMethod::kRangeSearch:
            return "range-search";
        case EnumerationMethod::kDirect:
            return "direct";
        case EnumerationMethod::kBruteForce:
            return "brute-force";
    }
    return "?";
}

EnumerationMethod parse_enumeration_method(const std::string& name) {
    for (auto m : {EnumerationMethod::kRangeSearch, EnumerationMethod::kDirect,
                   EnumerationMethod::kBruteForce})
        if (name == to_string(m)) return m;
    throw InputError("enumeration",
                     "'" + name + "' is not a method; use range-search, direct or brute-force");
}

void find_equilibrium_grasps(const std::vector<Eigen::Vector3d>& v, EnumerationMethod method,
                             EnumerationWorkspace& workspace, std::vector<SpanningQuad>& out) {
    if (v.size() < 4) return;
    // Polling costs a call per first index: only worth it where the enumeration is long.
    const std::function<bool()>* stop =
        v.size() >= kStopCheckSize && workspace.stop ? &workspace.stop : nullptr;
    switch (method) {
        case EnumerationMethod::kRangeSearch:
            range_search(v, stop, workspace, out);
            break;
        case EnumerationMethod::kDirect:
            direct(v, stop, workspace, out);
            break;
        case EnumerationMethod::kBruteForce:
            brute_force(v, stop, out);
            break;
    }
}

}  // namespace fcgrasp
