// fc_grasp_search against its oracle: a naive, literal implementation of Section III written here
// from the paper's pseudo code (no traversal, spanning or enumeration code of the library), which
// must return exactly the same grasps, each with exactly the same concurrency point.
//
// What the oracle does, and where it follows the search's own conventions rather than the paper:
// - C* is the search's initial cube (SearchParams::cube_scale × the longest side of the points'
//   bounding box, centred on the box); a cell C_j of a cube C is the j-th cube of its m×m×m
//   partition, j = (iz·m + iy)·m + ix, and sub-cells partition their parent cell.
// - Line 3: T_j holds the points s of T whose FULL axis line {s + t·n(s), t ∈ R} crosses C_j (the
//   friction cones are double sided), decided here by a slab test of every point against every
//   cell; the search walks each line through the grid (Section III-D). Lines that only touch a
//   cell (within rounding of a face, edge or corner) may go either way in both; the fixtures
//   below are generic, so none does.
// - Line 5: the normals of T_j positively span R^3, tested by brute force over the planes through
//   pairs of them. Line 4 counts |T_j| >= 4 on the points, not on the normals.
// - Lines 6-7: the K points p of a cell are drawn from a stream seeded by `seed` and the cell's
//   path (the search's seeding, replicated below) whether or not they lead to a grasp, and only
//   in cells that pass line 5.
// - Line 8: M = the points of T_j whose double cone contains p: the angle between the line s-p
//   and the axis is below the half angle. The cones are not the friction cones of half angle θ
//   but the search's certificate cones of half angle θ', tan θ' = tan θ · cos(π/16), the
//   circular cones inside the exact test's inscribed 16-edged cones (the search's margin, see
//   SearchParams::certificate_cone_edges); the oracle derives θ' itself.
// - Line 9: every 4-subset of M whose force directions (unit vectors along s-p, oriented into the
//   object, v·n >= 0) positively span R^3 (Proposition 1, P2), found by brute force. No test of
//   coplanar contacts: neither the paper's search nor the library's does one (the planner's
//   certificate check does).
// - Line 11 recurses while d <= D: D levels of cells in all. D = 2, 3 and 4 are compared: the
//   search runs levels 1 and 2 in its top-level tasks and deeper levels in a recursion whose
//   order (a cell's samples before its sub-cells) only shows once a third-level cell has
//   sub-cells, at D = 4.
// - Canonical order (fc_grasp_search's contract): cells depth first by index, each cell's own K
//   samples before its sub-cells, samples in draw order, 4-sets at one p lexicographically; a
//   grasp is kept once, at its first occurrence, with that occurrence's p as its certificate.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "grasp/search.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// The search's random streams, replicated: a cell's path is splitmix64 of its parent's path mixed
// with its index (the root's is splitmix64(seed)), and its points p come from xoshiro256** seeded
// by four successive splitmix64 of the path, 53 bits per coordinate.

std::uint64_t mix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

std::uint64_t root_path(std::uint64_t seed) { return mix64(seed); }

std::uint64_t child_path(std::uint64_t parent, std::uint32_t index) {
    return mix64(parent ^ (0xD1B54A32D192ED03ull * (index + 1)));
}

class Xoshiro256 {
  public:
    explicit Xoshiro256(std::uint64_t path) {
        for (int i = 0; i < 4; ++i) s_[i] = path = mix64(path);
    }
    double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t next() {
        const std::uint64_t out = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return out;
    }
    std::uint64_t s_[4];
};

// ---------------------------------------------------------------------------------------------
// The oracle.

/// An isothetic cube: its lowest corner and its side.
struct Box {
    Eigen::Vector3d lo;
    double side;
};

/// Cell (ix, iy, iz) of the m×m×m partition of `c`.
Box cell_of(const Box& c, int m, int ix, int iy, int iz) {
    const double h = c.side / m;
    return Box{Eigen::Vector3d(c.lo.x() + h * ix, c.lo.y() + h * iy, c.lo.z() + h * iz), h};
}

/// Slab test: does the full line {o + t·d, t ∈ R} cross the cube `b`?
bool line_crosses(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Box& b) {
    double t_in = -std::numeric_limits<double>::infinity();
    double t_out = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        const double lo = b.lo[a], hi = b.lo[a] + b.side;
        if (d[a] == 0.0) {
            if (o[a] < lo || o[a] > hi) return false;
            continue;
        }
        const double t0 = (lo - o[a]) / d[a], t1 = (hi - o[a]) / d[a];
        t_in = std::max(t_in, std::min(t0, t1));
        t_out = std::min(t_out, std::max(t0, t1));
    }
    return t_in < t_out;
}

/// Section III-B by brute force: vectors positively span R^3 iff they span R^3 and no plane
/// through the origin has all of them on one closed side. If such a plane exists, one exists
/// through two of the vectors (an extreme ray of the dual cone is orthogonal to two of them), so
/// only the planes through pairs are tried; the pair itself lies on its plane and is not judged.
bool positively_span_brute_force(const std::vector<Eigen::Vector3d>& v) {
    const std::size_t n = v.size();
    bool spans_r3 = false;
    for (std::size_t i = 0; i < n && !spans_r3; ++i)
        for (std::size_t j = i + 1; j < n && !spans_r3; ++j)
            for (std::size_t k = j + 1; k < n && !spans_r3; ++k)
                spans_r3 = std::abs(v[i].dot(v[j].cross(v[k]))) > 1e-9;
    if (!spans_r3) return false;
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t j = i + 1; j < n; ++j) {
            const Eigen::Vector3d u = v[i].cross(v[j]);
            if (u.norm() <= 1e-9) continue;  // (anti)parallel: no plane
            bool above = false, below = false;
            for (std::size_t k = 0; k < n; ++k) {
                if (k == i || k == j) continue;
                const double side = u.dot(v[k]);
                above = above || side > 0.0;
                below = below || side < 0.0;
            }
            if (!(above && below)) return false;
        }
    }
    return true;
}

/// Four vectors positively span R^3 iff λ0 v0 + λ1 v1 + λ2 v2 + v3 = 0 has a solution with all
/// λ > 0 and v0, v1, v2 independent (then they span R^3 and every vector is a positive
/// combination).
bool four_positively_span(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
    Eigen::Matrix3d A;
    A << a, b, c;
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
    if (!lu.isInvertible()) return false;
    const Eigen::Vector3d x = lu.solve(-d);
    return x.minCoeff() > 0.0;
}

struct OracleGrasp {
    ContactIndices indices;
    Eigen::Vector3d point;
};

struct OracleResult {
    std::vector<OracleGrasp> grasps;  ///< canonical order
    std::uint64_t raw_found = 0, cells_searched = 0, cells_pruned = 0;
    Box initial{Eigen::Vector3d::Zero(), 0.0};
};

/// fc_grasp_search(S, C*, 1) of Section III-A, literally.
class Oracle {
  public:
    /// `cos_cone`: the cosine of the half angle of the cones of line 8.
    Oracle(const SurfacePoints& points, const SearchParams& params, double cos_cone)
        : points_(points), params_(params), cos_cone_(cos_cone) {}

    OracleResult run() {
        Eigen::Vector3d lo = points_.positions[0], hi = lo;
        for (const Eigen::Vector3d& x : points_.positions) {
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], x[a]);
                hi[a] = std::max(hi[a], x[a]);
            }
        }
        const double side = params_.cube_scale * (hi - lo).maxCoeff();
        for (int a = 0; a < 3; ++a) out_.initial.lo[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * side;
        out_.initial.side = side;
        std::vector<std::uint32_t> all(points_.size());
        for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
        search(all, out_.initial, 1, root_path(params_.seed));
        return out_;
    }

  private:
    void search(const std::vector<std::uint32_t>& T, const Box& C, int d, std::uint64_t path) {
        if (d > params_.depth) return;  // line 1
        const int m = params_.subdivision;
        for (int iz = 0; iz < m; ++iz) {
            for (int iy = 0; iy < m; ++iy) {
                for (int ix = 0; ix < m; ++ix) {
                    const auto j = static_cast<std::uint32_t>((iz * m + iy) * m + ix);
                    const Box Cj = cell_of(C, m, ix, iy, iz);  // line 2
                    std::vector<std::uint32_t> Tj;             // line 3
                    for (const std::uint32_t s : T)
                        if (line_crosses(points_.positions[s], points_.normals[s], Cj))
                            Tj.push_back(s);
                    if (Tj.size() < 4) continue;  // line 4
                    std::vector<Eigen::Vector3d> L;
                    for (const std::uint32_t s : Tj) L.push_back(points_.normals[s]);
                    if (!positively_span_brute_force(L)) {  // line 5
                        ++out_.cells_pruned;
                        continue;
                    }
                    ++out_.cells_searched;
                    const std::uint64_t cell_path = child_path(path, j);
                    Xoshiro256 rng(cell_path);
                    for (int i = 0; i < params_.samples_per_cell; ++i) {  // line 6
                        const double u = rng.uniform01(), v = rng.uniform01(), w = rng.uniform01();
                        const Eigen::Vector3d p(Cj.lo.x() + Cj.side * u, Cj.lo.y() + Cj.side * v,
                                                Cj.lo.z() + Cj.side * w);  // line 7
                        find_equilibrium_grasps(Tj, p);                    // lines 8-9
                    }
                    search(Tj, Cj, d + 1, cell_path);  // line 11
                }
            }
        }
    }

    void find_equilibrium_grasps(const std::vector<std::uint32_t>& Tj, const Eigen::Vector3d& p) {
        std::vector<std::uint32_t> M;
        std::vector<Eigen::Vector3d> v;
        for (const std::uint32_t s : Tj) {
            const Eigen::Vector3d to_p = p - points_.positions[s];
            const double cos_angle = to_p.dot(points_.normals[s]) / to_p.norm();
            if (!(std::abs(cos_angle) > cos_cone_)) continue;  // line 8
            M.push_back(s);
            v.push_back((cos_angle >= 0.0 ? 1.0 : -1.0) * to_p / to_p.norm());
        }
        const std::size_t n = M.size();
        for (std::size_t a = 0; a < n; ++a)
            for (std::size_t b = a + 1; b < n; ++b)
                for (std::size_t c = b + 1; c < n; ++c)
                    for (std::size_t d = c + 1; d < n; ++d) {
                        if (!four_positively_span(v[a], v[b], v[c], v[d])) continue;
                        ++out_.raw_found;
                        const ContactIndices q{M[a], M[b], M[c], M[d]};
                        if (seen_.insert(q).second) out_.grasps.push_back({q, p});
                    }
    }

    const SurfacePoints& points_;
    const SearchParams& params_;
    const double cos_cone_;
    std::set<ContactIndices> seen_;
    OracleResult out_;
};

// ---------------------------------------------------------------------------------------------
// Fixtures: generic shapes with unit inward normals.

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    const double z = 2.0 * uniform01(rng) - 1.0, a = 2.0 * kPi * uniform01(rng);
    const double r = std::sqrt(1.0 - z * z);
    return {r * std::cos(a), r * std::sin(a), z};
}

/// `n` tilted by an angle uniform in [0, max_deg] about a random axis orthogonal to it.
Eigen::Vector3d perturbed(const Eigen::Vector3d& n, double max_deg, std::mt19937_64& rng) {
    const Eigen::Vector3d axis = n.cross(random_unit(rng)).normalized();
    const double angle = max_deg * kPi / 180.0 * uniform01(rng);
    return (Eigen::AngleAxisd(angle, axis) * n).normalized();
}

/// Radius 0.1 about the origin, uniform by area.
SurfacePoints sphere(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d d = random_unit(rng);
        s.positions.push_back(0.1 * d);
        s.normals.push_back(-d);
    }
    return s;
}

/// R = 0.1, r = 0.05 about the z axis, uniform by area.
SurfacePoints torus(int n, std::uint64_t seed) {
    constexpr double kMajor = 0.1, kMinor = 0.05;
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    while (static_cast<int>(s.size()) < n) {
        const double u = 2.0 * kPi * uniform01(rng), v = 2.0 * kPi * uniform01(rng);
        if (uniform01(rng) * (kMajor + kMinor) > kMajor + kMinor * std::cos(v)) continue;
        const double ring = kMajor + kMinor * std::cos(v);
        s.positions.emplace_back(ring * std::cos(u), ring * std::sin(u), kMinor * std::sin(v));
        s.normals.push_back(
            -Eigen::Vector3d(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v)));
    }
    return s;
}

/// A rounded box |x/a|^4 + |y/b|^4 + |z/c|^4 = 1 with a, b, c = 0.1, 0.06, 0.04: flat faces whose
/// normals stay close to the axes, joined by rounded edges. Points are the surface points along
/// uniform directions from the centre; normals are the inward gradients.
SurfacePoints rounded_box(int n, std::uint64_t seed) {
    const Eigen::Vector3d axes(0.1, 0.06, 0.04);
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d u = random_unit(rng);
        const Eigen::Vector3d q = u.cwiseQuotient(axes);
        const Eigen::Vector3d x = u / std::pow(q.array().pow(4).sum(), 0.25);
        const Eigen::Vector3d r = x.cwiseQuotient(axes);
        s.positions.push_back(x);
        s.normals.push_back(-r.array().pow(3).matrix().cwiseQuotient(axes).normalized());
    }
    return s;
}

/// An ellipsoid with semi-axes 0.09, 0.06, 0.05, its inward normals tilted up to `tilt_deg`.
SurfacePoints perturbed_ellipsoid(int n, std::uint64_t seed, double tilt_deg,
                                  const Eigen::Vector3d& axes = Eigen::Vector3d(0.09, 0.06, 0.05)) {
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d x = axes.cwiseProduct(random_unit(rng));
        s.positions.push_back(x);
        const Eigen::Vector3d inward = -x.cwiseQuotient(axes.cwiseProduct(axes)).normalized();
        s.normals.push_back(perturbed(inward, tilt_deg, rng));
    }
    return s;
}

struct Case {
    std::string name;
    std::function<SurfacePoints()> shape;
    double half_angle_deg;
    int subdivision, samples_per_cell;
    double cube_scale;
    std::uint64_t seed;
    std::size_t min_grasps;  ///< the case must not be trivial
};

std::ostream& operator<<(std::ostream& out, const Case& c) { return out << c.name; }

std::string describe(const ContactIndices& q) {
    return std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " +
           std::to_string(q[3]);
}

class SearchOracle : public ::testing::TestWithParam<Case> {};

TEST_P(SearchOracle, SameGraspsAndConcurrencyPointsAtDepthsTwoToFour) {
    const Case& c = GetParam();
    const SurfacePoints points = c.shape();
    // Unit up to rounding, so the search uses the normals as given (it renormalises only those off
    // by more than 1e-12) and both see the same ones.
    for (const Eigen::Vector3d& n : points.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-12);
    std::uint64_t cells_searched_at_depth_2 = 0;
    for (const int depth : {2, 3, 4}) {
        SearchParams params;
        params.half_angle_deg = c.half_angle_deg;
        params.depth = depth;
        params.subdivision = c.subdivision;
        params.samples_per_cell = c.samples_per_cell;
        params.cube_scale = c.cube_scale;
        params.seed = c.seed;
        params.threads = 2;
        const std::string label = c.name + ", D = " + std::to_string(depth);

        const auto t0 = std::chrono::steady_clock::now();
        const SearchResult got = fc_grasp_search(points, params);
        const auto t1 = std::chrono::steady_clock::now();
        const double tan_cone = std::tan(c.half_angle_deg * kPi / 180.0) * std::cos(kPi / 16.0);
        const double cos_cone = 1.0 / std::sqrt(1.0 + tan_cone * tan_cone);
        const OracleResult want = Oracle(points, params, cos_cone).run();
        const auto t2 = std::chrono::steady_clock::now();
        std::cout << "[ oracle   ] " << label << ": " << points.size() << " points, "
                  << want.grasps.size() << " grasps, " << want.raw_found << " raw, "
                  << want.cells_searched << " cells searched, " << want.cells_pruned
                  << " pruned; search " << std::chrono::duration<double>(t1 - t0).count()
                  << " s, oracle " << std::chrono::duration<double>(t2 - t1).count() << " s\n";

        EXPECT_GE(want.grasps.size(), c.min_grasps) << label;
        EXPECT_GT(want.cells_pruned, 0u) << label << ": line 5 is never exercised";
        EXPECT_TRUE(got.stats.initial_cube.min_corner == want.initial.lo) << label;
        EXPECT_EQ(got.stats.initial_cube.side, want.initial.side) << label;
        EXPECT_EQ(got.stats.cells_searched, want.cells_searched) << label;
        EXPECT_EQ(got.stats.cells_pruned, want.cells_pruned) << label;
        EXPECT_EQ(got.stats.raw_found, want.raw_found) << label;
        EXPECT_EQ(got.stats.stopped_early, "") << label;
        if (depth == 2) cells_searched_at_depth_2 = want.cells_searched;
        if (depth == 3) {
            EXPECT_GT(want.cells_searched, cells_searched_at_depth_2)
                << label << ": no cell of the third level is searched";
        }

        // The same set of 4-sets.
        std::map<ContactIndices, Eigen::Vector3d> want_points, got_points;
        for (const OracleGrasp& g : want.grasps) want_points.emplace(g.indices, g.point);
        for (const FoundGrasp& g : got.grasps) got_points.emplace(g.indices, g.certificate.point);
        ASSERT_EQ(got_points.size(), got.grasps.size()) << label << ": repeated grasps";
        int reported = 0;
        for (const auto& [q, p] : want_points)
            if (!got_points.count(q) && reported++ < 10)
                ADD_FAILURE() << label << ": the search misses " << describe(q)
                              << " (p = " << p.transpose() << ")";
        for (const auto& [q, p] : got_points)
            if (!want_points.count(q) && reported++ < 10)
                ADD_FAILURE() << label << ": the search adds " << describe(q)
                              << " (p = " << p.transpose() << ")";
        ASSERT_EQ(reported, 0) << label << ": " << got.grasps.size() << " grasps, oracle "
                               << want.grasps.size();
        // Each with the point of its first occurrence, bit for bit.
        for (const auto& [q, p] : want_points) {
            const Eigen::Vector3d& g = got_points.at(q);
            if (!(g == p) && reported++ < 10)
                ADD_FAILURE() << label << ": grasp " << describe(q) << " certified at "
                              << g.transpose() << ", its first occurrence is at " << p.transpose();
        }
        ASSERT_EQ(reported, 0) << label;
        // And in the canonical order.
        for (std::size_t i = 0; i < want.grasps.size(); ++i)
            ASSERT_EQ(got.grasps[i].indices, want.grasps[i].indices) << label << ", grasp " << i;
    }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, SearchOracle,
    ::testing::Values(
        Case{"sphere", [] { return sphere(36, 11); }, 10.0, 10, 8, 2.0, 1, 5000},
        Case{"perturbed_sphere",
             [] { return perturbed_ellipsoid(50, 15, 1.5, Eigen::Vector3d::Constant(0.1)); }, 12.0,
             5, 8, 2.0, 5, 30000},
        Case{"torus", [] { return torus(60, 12); }, 20.0, 3, 8, 2.0, 2, 500},
        Case{"rounded_box", [] { return rounded_box(50, 13); }, 20.0, 3, 8, 1.5, 3, 500},
        Case{"perturbed_ellipsoid", [] { return perturbed_ellipsoid(60, 14, 5.0); }, 18.0, 2, 16,
             2.0, 4, 30}),
    [](const ::testing::TestParamInfo<Case>& param) { return param.param.name; });

}  // namespace
}  // namespace fcgrasp
