#include "grasp/epsilon.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "grasp/numeric.hpp"

namespace fcgrasp::detail {
namespace {

constexpr int kDim = 6;
constexpr int kFacetVertices = kDim;  // simplicial facets of a 6D polytope

struct Facet {
    std::array<std::uint8_t, kFacetVertices> v;  // ascending point indices
    std::array<double, kDim> n;                  // outward unit normal
    double b = 0.0;                              // n·x <= b on the partial hull; origin's distance
    std::array<std::int32_t, kFacetVertices> nb;  // the facet across the ridge without v[k]
    bool alive = true;
    std::int32_t seen = -1;  // iteration whose visibility search reached this facet
};

// Scratch reused by each thread's calls, so the kernel does not allocate after its first use.
struct Workspace {
    std::vector<Facet> facets;
    std::vector<std::int32_t> stack, visible, created;
    struct Slot {
        std::uint64_t key;
        std::int32_t value;   // facet·8 + slot, -1 once matched
        std::uint32_t stamp;  // the use the slot belongs to; older stamps are empty
    };
    std::vector<Slot> table;
    std::uint32_t stamp = 0;
    std::vector<std::uint8_t> in_hull;
};

Workspace& workspace() {
    thread_local Workspace ws;
    return ws;
}

double dot(const double* a, const double* b) {
    double s = 0.0;
    for (int d = 0; d < kDim; ++d) s += a[d] * b[d];
    return s;
}

// Unit normal of the hyperplane through six points (Gaussian elimination with full pivoting on
// the 5 x 6 matrix of differences), oriented away from `inside`. False if the points are
// affinely dependent to round-off or `inside` lies on the plane.
bool facet_plane(const double* w, Facet& f, const double* inside, double scale) {
    double a[kDim - 1][kDim];
    const double* p0 = w + kDim * f.v[0];
    for (int r = 0; r < kDim - 1; ++r) {
        const double* p = w + kDim * f.v[r + 1];
        for (int d = 0; d < kDim; ++d) a[r][d] = p[d] - p0[d];
    }
    std::array<int, kDim> col{};
    for (int d = 0; d < kDim; ++d) col[d] = d;
    const double tiny = 1e-13 * scale;
    for (int k = 0; k < kDim - 1; ++k) {
        int pr = k, pc = k;
        double best = 0.0;
        for (int r = k; r < kDim - 1; ++r)
            for (int c = k; c < kDim; ++c) {
                const double v = std::abs(a[r][col[c]]);
                if (v > best) {
                    best = v;
                    pr = r;
                    pc = c;
                }
            }
        if (!(best > tiny)) return false;
        if (pr != k)
            for (int c = 0; c < kDim; ++c) std::swap(a[k][c], a[pr][c]);
        std::swap(col[k], col[pc]);
        const double inv = 1.0 / a[k][col[k]];
        for (int r = k + 1; r < kDim - 1; ++r) {
            const double factor = a[r][col[k]] * inv;
            if (factor == 0.0) continue;
            for (int c = k; c < kDim; ++c) a[r][col[c]] -= factor * a[k][col[c]];
        }
    }
    // Free variable col[5] = 1; back-substitute the pivot variables.
    std::array<double, kDim> n{};
    n[col[kDim - 1]] = 1.0;
    for (int k = kDim - 2; k >= 0; --k) {
        double s = 0.0;
        for (int c = k + 1; c < kDim; ++c) s += a[k][col[c]] * n[col[c]];
        n[col[k]] = -s / a[k][col[k]];
    }
    double norm = std::sqrt(dot(n.data(), n.data()));
    if (!(norm > 0.0) || !std::isfinite(norm)) return false;
    for (double& x : n) x /= norm;
    // The offset averaged over the six vertices spreads the round-off of the normal evenly.
    double b = 0.0;
    for (int k = 0; k < kFacetVertices; ++k) b += dot(n.data(), w + kDim * f.v[k]);
    b /= kFacetVertices;
    const double side = dot(n.data(), inside) - b;
    if (std::abs(side) <= 1e-12 * scale) return false;
    if (side > 0.0) {
        for (double& x : n) x = -x;
        b = -b;
    }
    f.n = n;
    f.b = b;
    return true;
}

// The wrench (f, a × f) of force f at arm a.
std::array<double, kDim> wrench_of(const double* a, const double* f) {
    return {f[0],
            f[1],
            f[2],
            a[1] * f[2] - a[2] * f[1],
            a[2] * f[0] - a[0] * f[2],
            a[0] * f[1] - a[1] * f[0]};
}

// Two unit tangents of a unit normal n.
void tangents(const double* n, double* t1, double* t2) {
    const double ax = std::abs(n[0]), ay = std::abs(n[1]), az = std::abs(n[2]);
    double e[3] = {0, 0, 0};
    e[ax <= ay && ax <= az ? 0 : (ay <= az ? 1 : 2)] = 1.0;
    t1[0] = n[1] * e[2] - n[2] * e[1];
    t1[1] = n[2] * e[0] - n[0] * e[2];
    t1[2] = n[0] * e[1] - n[1] * e[0];
    const double len = std::sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
    for (int d = 0; d < 3; ++d) t1[d] /= len;
    t2[0] = n[1] * t1[2] - n[2] * t1[1];
    t2[1] = n[2] * t1[0] - n[0] * t1[2];
    t2[2] = n[0] * t1[1] - n[1] * t1[0];
}

// The hyperplane holding the whole wrench disks of two contacts i and j passes through the
// origin: its normal is the line through the two contacts in Plücker form, (a_j × a_i, a_i - a_j)
// (forces at i and j have no moment about that line, so they contribute 0 and only the other two
// contacts resist the torque about it). Zero when the arms coincide.
std::array<double, kDim> pair_plane_normal(const double* ai, const double* aj) {
    return {aj[1] * ai[2] - aj[2] * ai[1],
            aj[2] * ai[0] - aj[0] * ai[2],
            aj[0] * ai[1] - aj[1] * ai[0],
            ai[0] - aj[0],
            ai[1] - aj[1],
            ai[2] - aj[2]};
}

// Support of contact i's circular cone wrench set in direction u, and its gradient (the
// maximising wrench).
double contact_support(const double* a, const double* n, double cos_theta, double sin_theta,
                       const std::array<double, kDim>& u, std::array<double, kDim>* grad) {
    const double v[3] = {u[0] + u[4] * a[2] - u[5] * a[1], u[1] + u[5] * a[0] - u[3] * a[2],
                         u[2] + u[3] * a[1] - u[4] * a[0]};
    const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    const double perp = std::sqrt(std::max(v2 - vn * vn, 0.0));
    if (grad) {
        double f[3];
        for (int d = 0; d < 3; ++d) {
            const double t = perp > 0.0 ? (v[d] - vn * n[d]) / perp : 0.0;
            f[d] = cos_theta * n[d] + sin_theta * t;
        }
        *grad = wrench_of(a, f);
    }
    return cos_theta * vn + sin_theta * perp;
}

// The least-norm point of the convex hull of g[active[0..count)], by trying every subset's
// affine least-norm point with non-negative weights (at most 15 subsets of at most 4 vectors).
bool least_norm_point(const std::array<std::array<double, kDim>, 4>& g,
                      const std::array<int, 4>& active, int count, std::array<double, kDim>& p) {
    double best = std::numeric_limits<double>::infinity();
    for (int mask = 1; mask < (1 << count); ++mask) {
        int idx[4];
        int k = 0;
        for (int b = 0; b < count; ++b)
            if (mask & (1 << b)) idx[k++] = active[b];
        // [G 1; 1ᵀ 0] [λ; -μ] = [0; 1]
        double m[5][6] = {};
        for (int r = 0; r < k; ++r) {
            for (int c = 0; c < k; ++c) m[r][c] = dot(g[idx[r]].data(), g[idx[c]].data());
            m[r][k] = 1.0;
            m[k][r] = 1.0;
        }
        m[k][k + 1] = 1.0;
        const int n = k + 1;
        bool singular = false;
        for (int c = 0; c < n && !singular; ++c) {
            int pr = c;
            for (int r = c + 1; r < n; ++r)
                if (std::abs(m[r][c]) > std::abs(m[pr][c])) pr = r;
            if (!(std::abs(m[pr][c]) > 1e-18)) {
                singular = true;
                break;
            }
            if (pr != c)
                for (int j = 0; j <= n; ++j) std::swap(m[c][j], m[pr][j]);
            for (int r = 0; r < n; ++r) {
                if (r == c) continue;
                const double f = m[r][c] / m[c][c];
                for (int j = c; j <= n; ++j) m[r][j] -= f * m[c][j];
            }
        }
        if (singular) continue;
        double lambda[4];
        bool ok = true;
        for (int r = 0; r < k; ++r) {
            lambda[r] = m[r][n] / m[r][r];
            ok = ok && lambda[r] >= -1e-12;
        }
        if (!ok) continue;
        std::array<double, kDim> q{};
        for (int r = 0; r < k; ++r)
            for (int d = 0; d < kDim; ++d) q[d] += lambda[r] * g[idx[r]][d];
        const double q2 = dot(q.data(), q.data());
        if (q2 < best) {
            best = q2;
            p = q;
        }
    }
    return std::isfinite(best);
}

}  // namespace

InradiusOutcome hull_inradius_expanding(const double* w, int m, const double* hint) {
    InradiusOutcome out;
    if (m < kDim + 1 || m > 256) return out;
    double scale = 0.0;
    for (int j = 0; j < m; ++j) scale = std::max(scale, std::sqrt(dot(w + kDim * j, w + kDim * j)));
    if (!(scale > 0.0) || !std::isfinite(scale)) return out;

    // Initial simplex, 7 affinely independent points. Without a hint, a large simplex (qhull's
    // idea): each next point is the one farthest from the affine hull of those chosen. With a hint
    // direction (a good guess of the nearest facet's normal), the point least along it and then
    // the six most along it that keep the simplex well shaped: the simplex's facet opposite the
    // first point is then near the answer, and the expansion needs few steps. The residuals of
    // every point are updated one Gram–Schmidt direction at a time.
    std::array<int, kDim + 1> chosen{};
    std::array<double, 256 * kDim> r;
    std::array<double, 256> score{};
    {
        int first = 0;
        if (hint) {
            for (int j = 0; j < m; ++j) score[j] = dot(hint, w + kDim * j);
            for (int j = 1; j < m; ++j)
                if (score[j] < score[first]) first = j;
        }
        const double* p0 = w + kDim * first;
        chosen[0] = first;
        for (int j = 0; j < m; ++j)
            for (int d = 0; d < kDim; ++d) r[kDim * j + d] = w[kDim * j + d] - p0[d];
        std::array<double, 256> res2;  // squared residuals, kept up to date with r
        for (int j = 0; j < m; ++j) res2[j] = dot(&r[kDim * j], &r[kDim * j]);
        for (int k = 1; k <= kDim; ++k) {
            int best = -1;
            double best2 = 0.0;
            for (int j = 0; j < m; ++j)
                if (res2[j] > best2) {
                    best2 = res2[j];
                    best = j;
                }
            if (best < 0 || !(best2 > 1e-20 * scale * scale)) return out;  // rank < 6
            if (hint) {
                // The most along the hint among points at least half the farthest's residual away.
                int pick = -1;
                for (int j = 0; j < m; ++j)
                    if (res2[j] >= 0.25 * best2 && (pick < 0 || score[j] > score[pick])) pick = j;
                best = pick;
            }
            // The residual afresh: the running norms drift by round-off.
            best2 = dot(&r[kDim * best], &r[kDim * best]);
            if (!(best2 > 1e-20 * scale * scale)) return out;
            chosen[k] = best;
            std::array<double, kDim> q;
            const double inv = 1.0 / std::sqrt(best2);
            for (int d = 0; d < kDim; ++d) q[d] = r[kDim * best + d] * inv;
            for (int j = 0; j < m; ++j) {
                double* rj = &r[kDim * j];
                const double t = dot(q.data(), rj);
                for (int d = 0; d < kDim; ++d) rj[d] -= t * q[d];
                res2[j] = std::max(res2[j] - t * t, 0.0);
            }
        }
    }
    std::array<double, kDim> inside{};
    for (const int c : chosen)
        for (int d = 0; d < kDim; ++d) inside[d] += w[kDim * c + d] / (kDim + 1);

    Workspace& ws = workspace();
    std::vector<Facet>& facets = ws.facets;
    facets.clear();
    ws.in_hull.assign(static_cast<std::size_t>(m), 0);
    std::array<int, kDim + 1> sorted = chosen;
    std::sort(sorted.begin(), sorted.end());
    // The simplex's facets: facet `skip` omits vertex `skip`; its ridge without its vertex k is
    // shared with the facet that omits that vertex instead.
    for (int skip = 0; skip <= kDim; ++skip) {
        Facet f;
        int k = 0;
        for (int i = 0; i <= kDim; ++i)
            if (i != skip) {
                f.v[k] = static_cast<std::uint8_t>(sorted[i]);
                f.nb[k] = i;
                ++k;
            }
        if (!facet_plane(w, f, inside.data(), scale)) return out;
        facets.push_back(f);
    }
    for (const int c : chosen) ws.in_hull[c] = 1;

    // Round-off of a support value against a facet offset: the data are O(scale).
    const double tol = 1e-13 * scale;
    for (int iteration = 0; iteration <= m; ++iteration) {
        std::int32_t nearest = -1;
        for (std::size_t i = 0; i < facets.size(); ++i)
            if (facets[i].alive && (nearest < 0 || facets[i].b < facets[nearest].b))
                nearest = static_cast<std::int32_t>(i);
        int s = -1;
        double hs = -std::numeric_limits<double>::infinity();
        {
            const Facet& f = facets[nearest];
            for (int j = 0; j < m; ++j) {
                const double v = dot(f.n.data(), w + kDim * j);
                if (v > hs) {
                    hs = v;
                    s = j;
                }
            }
            if (hs <= f.b + tol || ws.in_hull[s]) {
                // The nearest facet supports conv(w): ε = b (an origin outside: not closure).
                out.radius = std::max(f.b, 0.0);
                out.ok = true;
                out.iterations = iteration;
                int alive = 0;
                for (const Facet& g : facets) alive += g.alive;
                out.facets = alive;
                return out;
            }
        }
        // The facets s sees, found from the nearest one across ridges (a connected set).
        const double* ps = w + kDim * s;
        std::vector<std::int32_t>& stack = ws.stack;
        std::vector<std::int32_t>& visible = ws.visible;
        stack.assign(1, nearest);
        visible.clear();
        facets[nearest].seen = iteration;
        while (!stack.empty()) {
            const std::int32_t g = stack.back();
            stack.pop_back();
            visible.push_back(g);
            for (int k = 0; k < kFacetVertices; ++k) {
                const std::int32_t h = facets[g].nb[k];
                if (facets[h].seen == iteration) continue;  // tested already, either way
                facets[h].seen = iteration;
                if (dot(facets[h].n.data(), ps) > facets[h].b + tol) stack.push_back(h);
            }
        }
        for (const std::int32_t g : visible) facets[g].alive = false;
        // The cone of s over the horizon: one new facet per ridge between a visible facet G and a
        // hidden one H. Its normal lies in the plane of G's and H's (all three are orthogonal to
        // the ridge) and holds s: n ∝ -d_H n_G + d_G n_H with d = n·s - b, a positive combination
        // of outward normals, so it is outward too. Six flops instead of an elimination; checked.
        std::vector<std::int32_t>& created = ws.created;
        created.clear();
        for (const std::int32_t g : visible) {
            for (int k = 0; k < kFacetVertices; ++k) {
                const std::int32_t h = facets[g].nb[k];
                if (!facets[h].alive) continue;  // interior ridge of the visible set
                Facet nf;
                int c = 0;
                bool placed = false;
                for (int q = 0; q < kFacetVertices; ++q) {
                    if (q == k) continue;
                    const std::uint8_t vq = facets[g].v[q];
                    if (!placed && s < vq) {
                        nf.v[c++] = static_cast<std::uint8_t>(s);
                        placed = true;
                    }
                    nf.v[c++] = vq;
                }
                if (!placed) nf.v[c++] = static_cast<std::uint8_t>(s);
                const double dg = dot(facets[g].n.data(), ps) - facets[g].b;
                const double dh = std::min(dot(facets[h].n.data(), ps) - facets[h].b, 0.0);
                double n2 = 0.0;
                for (int d = 0; d < kDim; ++d) {
                    nf.n[d] = -dh * facets[g].n[d] + dg * facets[h].n[d];
                    n2 += nf.n[d] * nf.n[d];
                }
                bool good = n2 > 0.0 && std::isfinite(n2);
                if (good) {
                    // The offset follows from the same combination (the ridge lies on both
                    // planes); s and the interior point check it with two dot products.
                    const double inv = 1.0 / std::sqrt(n2);
                    for (double& x : nf.n) x *= inv;
                    nf.b = (-dh * facets[g].b + dg * facets[h].b) * inv;
                    good = std::abs(dot(nf.n.data(), ps) - nf.b) <= 1e-12 * scale &&
                           dot(nf.n.data(), inside.data()) < nf.b;
                }
                if (!good && !facet_plane(w, nf, inside.data(), scale)) return out;
                // Link across the horizon ridge: the slot of nf opposite s faces h.
                const std::int32_t id = static_cast<std::int32_t>(facets.size());
                int s_slot = 0;
                while (nf.v[s_slot] != s) ++s_slot;
                nf.nb.fill(-1);
                nf.nb[s_slot] = h;
                for (int q = 0; q < kFacetVertices; ++q)
                    if (facets[h].nb[q] == g) facets[h].nb[q] = id;
                facets.push_back(nf);
                created.push_back(id);
            }
        }
        // Link the new facets with each other: they share the ridges that contain s, matched in
        // a small open-addressing table keyed by the ridge's five vertices.
        auto& table = ws.table;
        std::size_t size = 1024;
        while (size < 4 * kFacetVertices * created.size()) size *= 2;
        if (table.size() < size) {
            table.assign(size, {0, -1, 0});
            ws.stamp = 0;
        }
        size = table.size();
        const std::uint32_t stamp = ++ws.stamp;
        std::size_t open = 0;
        for (const std::int32_t id : created) {
            const Facet& f = facets[id];
            // Key of the ridge without vertex k: the bytes before k, then those after it (+1 so
            // that no key is 0, the empty slot).
            std::array<std::uint64_t, kFacetVertices + 1> prefix{};
            for (int q = 0; q < kFacetVertices; ++q) prefix[q + 1] = (prefix[q] << 8) | f.v[q];
            for (int k = 0; k < kFacetVertices; ++k) {
                if (f.v[k] == s) continue;
                const int after = kFacetVertices - 1 - k;
                const std::uint64_t tail = prefix[kFacetVertices] & ((1ull << (8 * after)) - 1);
                const std::uint64_t key = ((prefix[k] << (8 * after)) | tail) + 1;
                std::size_t slot = (splitmix64(key) >> 40) & (size - 1);
                while (table[slot].stamp == stamp && table[slot].key != key)
                    slot = (slot + 1) & (size - 1);
                Workspace::Slot& e = table[slot];
                if (e.stamp != stamp) {
                    e = {key, id * 8 + k, stamp};
                    ++open;
                } else if (e.value >= 0) {
                    facets[e.value / 8].nb[e.value % 8] = id;
                    facets[id].nb[k] = e.value / 8;
                    e.value = -1;  // matched: a third facet on it would be an error
                    --open;
                } else {
                    return out;  // a ridge of three new facets: not a manifold
                }
            }
        }
        if (open != 0) return out;  // a ridge without its partner: the horizon is not closed
        ws.in_hull[s] = 1;
    }
    return out;  // more steps than points: round-off trouble
}

double circular_contact_support(const double* arm, const double* normal, double cos_theta,
                                double sin_theta, const double* u) {
    std::array<double, kDim> dir;
    std::copy(u, u + kDim, dir.begin());
    return contact_support(arm, normal, cos_theta, sin_theta, dir, nullptr);
}

double circular_support_bound(const double* arms, const double* normals, double cos_theta,
                              double sin_theta, int descent_steps, double* direction) {
    // Axial wrench (n, a × n) of each contact.
    std::array<std::array<double, kDim>, 4> axial;
    for (int i = 0; i < 4; ++i) axial[i] = wrench_of(arms + 3 * i, normals + 3 * i);
    // Support of the circular cones' wrench sets in direction u (any length: it is homogeneous).
    const auto support = [&](const std::array<double, kDim>& u) {
        double best = -std::numeric_limits<double>::infinity();
        for (int i = 0; i < 4; ++i)
            best = std::max(best, contact_support(arms + 3 * i, normals + 3 * i, cos_theta,
                                                  sin_theta, u, nullptr));
        return best;
    };
    const auto unit = [](std::array<double, kDim> u) {
        const double norm = std::sqrt(dot(u.data(), u.data()));
        for (double& x : u) x /= norm;
        return u;
    };
    std::array<double, kDim> best_u{};
    double best = std::numeric_limits<double>::infinity();
    const auto consider = [&](const std::array<double, kDim>& dir) {
        const double norm = std::sqrt(dot(dir.data(), dir.data()));
        if (!(norm > 1e-12)) return;
        std::array<double, kDim> u;
        for (int d = 0; d < kDim; ++d) u[d] = -dir[d] / norm;
        const double h = support(u);
        if (h < best) {
            best = h;
            best_u = u;
        }
    };
    for (int i = 0; i < 4; ++i) consider(axial[i]);
    for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
            std::array<double, kDim> s;
            for (int d = 0; d < kDim; ++d) s[d] = axial[i][d] + axial[j][d];
            consider(s);
        }
    // The planes through two whole friction disks are the flat facets of the hull of the circular
    // cones (see pair_plane_normal); the nearest facet is often one of them or near one.
    for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
            std::array<double, kDim> u = pair_plane_normal(arms + 3 * i, arms + 3 * j);
            consider(u);
            for (double& x : u) x = -x;
            consider(u);
        }
    for (int skip = 0; skip < 4; ++skip) {
        std::array<double, kDim> s{};
        for (int i = 0; i < 4; ++i)
            if (i != skip)
                for (int d = 0; d < kDim; ++d) s[d] += axial[i][d];
        consider(s);
    }
    // Steepest descent on the sphere for a maximum of smooth functions: the direction is minus the
    // least-norm point of the hull of the tangent gradients of the nearly active contacts (the
    // ε-subdifferential), which does not zigzag between kinks as a single subgradient does.
    std::array<double, kDim> u = best_u;
    double step = 0.25;
    double spread = 0.05;  // contacts within this fraction of the maximum count as active
    for (int it = 0; it < descent_steps && std::isfinite(best) && step > 1e-6; ++it) {
        std::array<double, 4> h{};
        std::array<std::array<double, kDim>, 4> g{};
        double top = -std::numeric_limits<double>::infinity();
        for (int i = 0; i < 4; ++i) {
            h[i] = contact_support(arms + 3 * i, normals + 3 * i, cos_theta, sin_theta, u, &g[i]);
            const double along = dot(g[i].data(), u.data());
            for (int d = 0; d < kDim; ++d) g[i][d] -= along * u[d];
            top = std::max(top, h[i]);
        }
        std::array<int, 4> active{};
        int count = 0;
        for (int i = 0; i < 4; ++i)
            if (h[i] >= top - spread * std::abs(top)) active[count++] = i;
        std::array<double, kDim> p{};
        if (!least_norm_point(g, active, count, p)) break;
        const double pn = std::sqrt(dot(p.data(), p.data()));
        if (!(pn > 1e-12)) {
            spread *= 0.3;  // stationary for this active set: look closer
            if (spread < 1e-6) break;
            continue;
        }
        std::array<double, kDim> trial;
        for (int d = 0; d < kDim; ++d) trial[d] = u[d] - step * p[d] / pn;
        trial = unit(trial);
        const double ht = support(trial);
        if (ht < top) {
            u = trial;
            if (ht < best) best_u = trial;
            best = std::min(best, ht);
            step *= 1.5;
        } else {
            step *= 0.4;
            spread = std::max(spread * 0.5, 1e-4);
        }
    }
    if (direction) std::copy(best_u.begin(), best_u.end(), direction);
    return std::max(best, 0.0);
}

double circumscribed_cone_bound(const double* arms, const double* normals, double cos_theta,
                                double sin_theta, int edges, bool* ok) {
    // Polygon vertices at the circle's normal level, at radius sinθ / cos(π/E): the polygon
    // circumscribes the circle, hence every inscribed polygon, and the hull contains theirs.
    const double radius = sin_theta / std::cos(kPi / edges);
    std::array<double, 4 * 8 * kDim> w{};
    const int e = std::min(edges, 8);
    for (int i = 0; i < 4; ++i) {
        double t1[3], t2[3];
        tangents(normals + 3 * i, t1, t2);
        for (int k = 0; k < e; ++k) {
            const double phi = 2.0 * kPi * k / e;
            const double c = std::cos(phi), s = std::sin(phi);
            double f[3];
            for (int d = 0; d < 3; ++d)
                f[d] = cos_theta * normals[3 * i + d] + radius * (c * t1[d] + s * t2[d]);
            const std::array<double, kDim> wr = wrench_of(arms + 3 * i, f);
            std::copy(wr.begin(), wr.end(), w.begin() + kDim * (i * e + k));
        }
    }
    double hint[kDim];
    circular_support_bound(arms, normals, cos_theta, sin_theta, 0, hint);
    const InradiusOutcome outcome = hull_inradius_expanding(w.data(), 4 * e, hint);
    if (ok) *ok = outcome.ok;
    return outcome.ok ? outcome.radius : std::numeric_limits<double>::infinity();
}

}  // namespace fcgrasp::detail
