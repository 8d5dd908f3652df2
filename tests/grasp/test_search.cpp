// fc_grasp_search (Section III-A): determinism, early stops, certificates and the paper's
// observations on a torus and a sphere.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "grasp/certificate.hpp"
#include "grasp/error.hpp"
#include "grasp/search.hpp"
#include "grasp/search_internal.hpp"
#include "grasp/traversal.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMajor = 0.1;   // R
constexpr double kMinor = 0.05;  // r

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// `n` points uniform by area on the torus about the z axis (rejection on the area element
/// R + r cos v), inward normals -(cos v cos u, cos v sin u, sin v).
SurfacePoints torus(int n, std::uint64_t seed) {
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

/// `n` points uniform on the sphere of radius `radius` about the origin with z > z_min · radius,
/// inward normals.
SurfacePoints sphere(int n, std::uint64_t seed, double radius = 0.1, double z_min = -1.0) {
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    while (static_cast<int>(s.size()) < n) {
        const double z = 2.0 * uniform01(rng) - 1.0, a = 2.0 * kPi * uniform01(rng);
        if (!(z > z_min)) continue;
        const double rho = std::sqrt(1.0 - z * z);
        const Eigen::Vector3d d(rho * std::cos(a), rho * std::sin(a), z);
        s.positions.push_back(radius * d);
        s.normals.push_back(-d);
    }
    return s;
}

/// Four contacts at the vertices of a regular tetrahedron on a sphere, inward normals.
SurfacePoints tetrahedron_contacts(const Eigen::Matrix3d& rotation) {
    SurfacePoints s;
    for (const Eigen::Vector3d& x : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                     Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)}) {
        const Eigen::Vector3d d = rotation * x.normalized();
        s.positions.push_back(0.1 * d);
        s.normals.push_back(-d);
    }
    return s;
}

SearchParams params_with(int depth, int threads,
                         EnumerationMethod method = EnumerationMethod::kDirect) {
    SearchParams p;
    p.depth = depth;
    p.threads = threads;
    p.enumeration = method;
    return p;
}

/// Identical grasps: same indices and bitwise the same certificate points, in the same order.
void expect_same_grasps(const std::vector<FoundGrasp>& expected, const std::vector<FoundGrasp>& got,
                        const std::string& label) {
    ASSERT_EQ(got.size(), expected.size()) << label;
    for (std::size_t i = 0; i < got.size(); ++i) {
        ASSERT_EQ(got[i].indices, expected[i].indices) << label << ", grasp " << i;
        ASSERT_TRUE(got[i].certificate.point == expected[i].certificate.point)
            << label << ", grasp " << i;
    }
}

/// The top-level cell (of the initial cube's m×m×m partition) containing a point.
std::uint32_t top_level_cell(const Cube& cube, int m, const Eigen::Vector3d& p) {
    std::uint32_t index[3];
    for (int a = 0; a < 3; ++a) {
        const int i = static_cast<int>(std::floor((p[a] - cube.min_corner[a]) / cube.side * m));
        index[a] = static_cast<std::uint32_t>(std::clamp(i, 0, m - 1));
    }
    return (index[2] * m + index[1]) * m + index[0];
}

/// The index of the first top-level cell crossed by at least 4 axes (m^3 if none): every cell
/// before it is trivially complete.
std::uint64_t first_cell_with_four_axes(const SurfacePoints& points, const Cube& cube, int m) {
    std::vector<int> count(static_cast<std::size_t>(m) * m * m, 0);
    std::vector<std::uint32_t> cells;
    for (std::size_t i = 0; i < points.size(); ++i) {
        cells.clear();
        traverse_line(cube, m, points.positions[i], points.normals[i], cells);
        for (const std::uint32_t c : std::set<std::uint32_t>(cells.begin(), cells.end()))
            ++count[c];
    }
    for (std::size_t c = 0; c < count.size(); ++c)
        if (count[c] >= 4) return c;
    return count.size();
}

class TorusSearch : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        points_ = new SurfacePoints(torus(300, 42));
        full_ = new SearchResult(fc_grasp_search(*points_, params_with(3, 2)));
    }
    static void TearDownTestSuite() {
        delete points_;
        delete full_;
    }
    static SurfacePoints* points_;
    static SearchResult* full_;  // depth 3, defaults otherwise
};

SurfacePoints* TorusSearch::points_ = nullptr;
SearchResult* TorusSearch::full_ = nullptr;

TEST_F(TorusSearch, ResultDoesNotDependOnThreadsOrEnumerationMethod) {
    ASSERT_GT(full_->grasps.size(), 1000u);
    for (const int depth : {2, 3}) {
        const SearchResult base = fc_grasp_search(*points_, params_with(depth, 1));
        ASSERT_GT(base.grasps.size(), 1000u);
        for (const int threads : {2, 4}) {
            expect_same_grasps(
                base.grasps, fc_grasp_search(*points_, params_with(depth, threads)).grasps,
                "depth " + std::to_string(depth) + ", threads " + std::to_string(threads));
        }
        for (const int threads : {1, 2}) {
            expect_same_grasps(
                base.grasps,
                fc_grasp_search(*points_,
                                params_with(depth, threads, EnumerationMethod::kRangeSearch))
                    .grasps,
                "depth " + std::to_string(depth) + ", range search, threads " +
                    std::to_string(threads));
        }
        if (depth == 3) expect_same_grasps(base.grasps, full_->grasps, "depth 3, threads 2");
    }
}

TEST_F(TorusSearch, StatsAreConsistent) {
    const SearchStats& s = full_->stats;
    EXPECT_EQ(s.num_points, 300u);
    EXPECT_EQ(s.num_grasps, full_->grasps.size());
    EXPECT_GE(s.raw_found, s.num_grasps);
    EXPECT_GT(s.cells_searched, 0u);
    EXPECT_EQ(s.top_level_cells, 1000u);
    EXPECT_EQ(s.cells_completed, 1000u);
    EXPECT_EQ(s.stopped_early, "");
    EXPECT_GE(s.first_grasp_s, 0.0);
    EXPECT_LE(s.first_grasp_s, s.search_s);
    // C*: centred on the points' box, twice its longest side.
    Eigen::Vector3d lo = points_->positions[0], hi = lo;
    for (const auto& x : points_->positions) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
    const Cube c = initial_cube(*points_, 2.0);
    EXPECT_EQ(s.initial_cube.side, c.side);
    EXPECT_TRUE(s.initial_cube.min_corner == c.min_corner);
    EXPECT_NEAR(c.side, 2.0 * (hi - lo).maxCoeff(), 1e-15);
    EXPECT_TRUE((c.min_corner + Eigen::Vector3d::Constant(0.5 * c.side)).isApprox(0.5 * (lo + hi)));
    // The torus box is about 0.3 × 0.3 × 0.1.
    EXPECT_NEAR(c.side, 2.0 * 2.0 * (kMajor + kMinor), 1e-2);
}

TEST_F(TorusSearch, ADifferentSeedDrawsOtherPoints) {
    SearchParams p = params_with(3, 2);
    p.seed = 2;
    const SearchResult other = fc_grasp_search(*points_, p);
    ASSERT_FALSE(other.grasps.empty());
    EXPECT_FALSE(other.grasps.size() == full_->grasps.size() &&
                 other.grasps[0].certificate.point == full_->grasps[0].certificate.point);
}

TEST_F(TorusSearch, MaxGraspsReturnsTheFirstGraspsOfTheFullRun) {
    ASSERT_GT(full_->grasps.size(), 500u);
    for (const std::uint64_t n : {1u, 50u, 500u}) {
        for (const int threads : {1, 2}) {
            SearchParams p = params_with(3, threads);
            p.max_grasps = n;
            const SearchResult r = fc_grasp_search(*points_, p);
            const std::vector<FoundGrasp> prefix(full_->grasps.begin(),
                                                 full_->grasps.begin() + static_cast<long>(n));
            expect_same_grasps(
                prefix, r.grasps,
                "max_grasps " + std::to_string(n) + ", threads " + std::to_string(threads));
            EXPECT_EQ(r.stats.stopped_early, "max_grasps");
            EXPECT_EQ(r.stats.num_grasps, n);
            EXPECT_LT(r.stats.cells_completed, r.stats.top_level_cells);
        }
    }
}

TEST_F(TorusSearch, GraspsAreDistinctAscendingAndCertified) {
    const double cos_theta = std::cos(10.0 * kPi / 180.0);
    std::set<ContactIndices> seen;
    const Cube& cube = full_->stats.initial_cube;
    for (const FoundGrasp& g : full_->grasps) {
        const ContactIndices& q = g.indices;
        ASSERT_TRUE(q[0] < q[1] && q[1] < q[2] && q[2] < q[3]);
        ASSERT_LT(q[3], points_->size());
        ASSERT_TRUE(seen.insert(q).second) << "repeated grasp";
        ASSERT_TRUE(check_certificate(*points_, q, g.certificate, cos_theta))
            << "grasp " << q[0] << " " << q[1] << " " << q[2] << " " << q[3];
        for (int a = 0; a < 3; ++a) {
            EXPECT_GE(g.certificate.point[a], cube.min_corner[a]);
            EXPECT_LE(g.certificate.point[a], cube.min_corner[a] + cube.side);
        }
    }
}

/// Grasps of `r` with a force direction (from its certificate) outside the cone of cosine
/// `cos_cone`.
std::size_t grasps_with_a_direction_outside(const SurfacePoints& points, const SearchResult& r,
                                            double cos_cone) {
    std::size_t count = 0;
    for (const FoundGrasp& g : r.grasps) {
        bool outside = false;
        for (const std::uint32_t s : g.indices) {
            const Eigen::Vector3d v = (g.certificate.point - points.positions[s]).normalized();
            outside = outside || !(std::abs(v.dot(points.normals[s])) > cos_cone);
        }
        count += outside;
    }
    return count;
}

TEST_F(TorusSearch, CertifiesOnlyDirectionsInsideTheInscribedConesInnerCone) {
    // θ' = atan(tan 10° · cos(π/16)) = 9.81°: a direction between θ' and θ may lie outside the
    // exact test's inscribed 16-edged cone, so the search must not certify it.
    const double cos_margin = certificate_cos_half_angle(10.0, 16);
    const double cos_theta = std::cos(10.0 * kPi / 180.0);
    ASSERT_GT(full_->grasps.size(), 1000u);
    EXPECT_EQ(grasps_with_a_direction_outside(*points_, *full_, cos_margin), 0u);
    for (const FoundGrasp& g : full_->grasps)
        ASSERT_TRUE(check_certificate(*points_, g.indices, g.certificate, cos_margin));
    // Without the margin (E → ∞, θ' = θ) the same run certifies such directions, so the check
    // above can fail. The cones only widen (same cells, same points p), so every grasp of the
    // run with the margin is found again.
    SearchParams no_margin = params_with(3, 2);
    no_margin.certificate_cone_edges = 1 << 30;
    const SearchResult loose = fc_grasp_search(*points_, no_margin);
    EXPECT_GT(grasps_with_a_direction_outside(*points_, loose, cos_margin), 0u);
    EXPECT_EQ(grasps_with_a_direction_outside(*points_, loose, cos_theta), 0u);
    std::set<ContactIndices> loose_set;
    for (const FoundGrasp& g : loose.grasps) loose_set.insert(g.indices);
    for (const FoundGrasp& g : full_->grasps) ASSERT_EQ(loose_set.count(g.indices), 1u);
    EXPECT_GT(loose.grasps.size(), full_->grasps.size());
}

TEST_F(TorusSearch, ConcurrencyPointsGatherAroundTheAxis) {
    // Fig. 8(b): the normals of a torus meet only on its axis of symmetry, so the concurrency
    // points scatter about the z axis, well inside the hole (radius R - r).
    std::vector<double> radius;
    for (const FoundGrasp& g : full_->grasps)
        radius.push_back(std::hypot(g.certificate.point.x(), g.certificate.point.y()));
    std::nth_element(radius.begin(), radius.begin() + radius.size() / 2, radius.end());
    EXPECT_LT(radius[radius.size() / 2], kMajor - kMinor);
}

TEST_F(TorusSearch, CancelBeforeTheCallStopsAtOnce) {
    const std::atomic<bool> cancel{true};
    SearchParams p = params_with(3, 2);
    p.cancel = &cancel;
    const SearchResult r = fc_grasp_search(*points_, p);
    EXPECT_EQ(r.stats.stopped_early, "interrupted");
    EXPECT_TRUE(r.grasps.empty());
    EXPECT_EQ(r.stats.cells_searched + r.stats.cells_pruned, 0u);
    // The finished prefix holds only the leading cells without 4 axes, which need no work.
    const std::uint64_t first = first_cell_with_four_axes(*points_, r.stats.initial_cube, 10);
    ASSERT_LT(first, 1000u);
    EXPECT_EQ(r.stats.cells_completed, first);
}

TEST_F(TorusSearch, CancelFlagLeftFalseChangesNothing) {
    const std::atomic<bool> cancel{false};
    SearchParams p = params_with(3, 2);
    p.cancel = &cancel;
    const SearchResult r = fc_grasp_search(*points_, p);
    EXPECT_EQ(r.stats.stopped_early, "");
    expect_same_grasps(full_->grasps, r.grasps, "cancel = false");
}

TEST_F(TorusSearch, TimeBudgetKeepsTheFullResultOfTheFinishedPrefix) {
    // Whatever the budget cuts, the result is the full run's grasps whose first occurrence lies in
    // a top-level cell of the finished prefix; that cell is the one holding the certificate point.
    const Cube& cube = full_->stats.initial_cube;
    int cut_midway = 0;
    for (const double budget : {1e-4, 3e-4, 1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2}) {
        for (const int threads : {1, 2}) {
            SearchParams p = params_with(3, threads);
            p.time_budget_s = budget;
            const SearchResult r = fc_grasp_search(*points_, p);
            const std::string label =
                "budget " + std::to_string(budget) + ", threads " + std::to_string(threads);
            std::vector<FoundGrasp> expected;
            for (const FoundGrasp& g : full_->grasps)
                if (top_level_cell(cube, 10, g.certificate.point) < r.stats.cells_completed)
                    expected.push_back(g);
            expect_same_grasps(expected, r.grasps, label);
            if (r.stats.cells_completed < r.stats.top_level_cells) {
                EXPECT_EQ(r.stats.stopped_early, "time_budget") << label;
                if (!r.grasps.empty()) ++cut_midway;
            } else {
                EXPECT_EQ(r.stats.stopped_early, "") << label;
            }
        }
    }
    // At least one budget must stop the run after some grasps and before the end.
    EXPECT_GT(cut_midway, 0);
}

TEST(Search, TinyTimeBudgetOnALargeTorusStopsBeforeAnyWork) {
    const SurfacePoints points = torus(2000, 7);
    SearchParams p = params_with(4, 2);
    p.time_budget_s = 1e-6;  // the top-level partition alone takes longer
    const SearchResult r = fc_grasp_search(points, p);
    EXPECT_EQ(r.stats.stopped_early, "time_budget");
    // The result is the full result restricted to the finished prefix, which holds only cells
    // without 4 axes: no grasps.
    EXPECT_TRUE(r.grasps.empty());
    EXPECT_EQ(r.stats.cells_completed, first_cell_with_four_axes(points, r.stats.initial_cube, 10));
    EXPECT_LT(r.stats.cells_completed, r.stats.top_level_cells);
}

TEST(Search, NormalsInOneHalfSpaceFindNothing) {
    // A cap of a sphere (z > 0.3 of the radius): every inward normal has z < -0.3, so no set of
    // them positively spans R^3 and every cell crossed by 4 axes is pruned (line 5).
    const SurfacePoints cap = sphere(300, 5, 0.1, 0.3);
    const SearchResult r = fc_grasp_search(cap, params_with(3, 2));
    EXPECT_TRUE(r.grasps.empty());
    EXPECT_EQ(r.stats.cells_searched, 0u);
    EXPECT_GT(r.stats.cells_pruned, 0u);
    EXPECT_EQ(r.stats.raw_found, 0u);
    EXPECT_EQ(r.stats.first_grasp_s, -1.0);
    EXPECT_EQ(r.stats.stopped_early, "");
}

TEST(Search, WholeSphereGraspsAreCertified) {
    // All axes of a sphere meet at its centre, so the search finds many grasps there.
    const SurfacePoints s = sphere(40, 6);
    const SearchResult r = fc_grasp_search(s, params_with(2, 2));
    ASSERT_GT(r.grasps.size(), 100u);
    const double cos_theta = std::cos(10.0 * kPi / 180.0);
    for (const FoundGrasp& g : r.grasps)
        ASSERT_TRUE(check_certificate(s, g.indices, g.certificate, cos_theta));
}

TEST(Search, RegularTetrahedronYieldsItsOneGrasp) {
    // Four contacts, inward normals meeting at the sphere's centre, default parameters (θ = 10°,
    // D = 4, m = 10, K = 8): the only 4-set is found, once.
    const Eigen::Matrix3d tilted =
        Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    for (const Eigen::Matrix3d& rotation : {Eigen::Matrix3d(Eigen::Matrix3d::Identity()), tilted}) {
        const SurfacePoints s = tetrahedron_contacts(rotation);
        const SearchResult r = fc_grasp_search(s, SearchParams{});
        ASSERT_EQ(r.grasps.size(), 1u);
        EXPECT_EQ(r.grasps[0].indices, (ContactIndices{0, 1, 2, 3}));
        EXPECT_TRUE(check_certificate(s, r.grasps[0].indices, r.grasps[0].certificate,
                                      std::cos(10.0 * kPi / 180.0)));
        EXPECT_EQ(r.stats.num_grasps, 1u);
        EXPECT_GE(r.stats.raw_found, 1u);
    }
}

/// Expects `params` to be rejected by validate() and by the search with subject `subject`.
void expect_rejected(const SearchParams& params, const std::string& subject) {
    try {
        params.validate();
        ADD_FAILURE() << subject << ": validate() accepted it";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), subject);
        EXPECT_FALSE(e.message().empty());
    }
    EXPECT_THROW(fc_grasp_search(tetrahedron_contacts(Eigen::Matrix3d::Identity()), params),
                 InputError)
        << subject;
}

TEST(SearchParams, ValidateNamesTheBadParameter) {
    EXPECT_NO_THROW(SearchParams{}.validate());
    SearchParams p;
    p.half_angle_deg = 0.0;
    expect_rejected(p, "half_angle_deg");
    p = SearchParams{};
    p.half_angle_deg = 90.0;
    expect_rejected(p, "half_angle_deg");
    p = SearchParams{};
    p.depth = 0;
    expect_rejected(p, "depth");
    p = SearchParams{};
    p.subdivision = 1;
    expect_rejected(p, "subdivision");
    p = SearchParams{};
    p.samples_per_cell = 0;
    expect_rejected(p, "samples_per_cell");
    p = SearchParams{};
    p.cube_scale = 0.5;
    expect_rejected(p, "cube_scale");
    p = SearchParams{};
    p.threads = -1;
    expect_rejected(p, "threads");
    p = SearchParams{};
    p.time_budget_s = -1.0;
    expect_rejected(p, "time_budget_s");
    p = SearchParams{};
    p.half_angle_deg = std::nan("");
    expect_rejected(p, "half_angle_deg");
    p = SearchParams{};
    p.cube_scale = std::nan("");
    expect_rejected(p, "cube_scale");
    p = SearchParams{};
    p.certificate_cone_edges = 2;
    expect_rejected(p, "certificate_cone_edges");
}

TEST(SearchParams, BoundaryValuesAreAccepted) {
    SearchParams p;
    p.half_angle_deg = 89.9;
    p.depth = 1;
    p.subdivision = 2;
    p.samples_per_cell = 1;
    p.cube_scale = 1.0;
    EXPECT_NO_THROW(p.validate());
}

TEST(Search, RejectsTooFewOrTooManyPointsAndMismatchedNormals) {
    SurfacePoints three = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    three.positions.pop_back();
    three.normals.pop_back();
    try {
        fc_grasp_search(three, SearchParams{});
        ADD_FAILURE() << "3 points accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "points");
    }
    SurfacePoints mismatched = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    mismatched.normals.pop_back();
    EXPECT_THROW(fc_grasp_search(mismatched, SearchParams{}), InputError);
    SurfacePoints same;
    for (int i = 0; i < 4; ++i) {
        same.positions.push_back(Eigen::Vector3d(1, 2, 3));
        same.normals.push_back(Eigen::Vector3d::UnitZ());
    }
    EXPECT_THROW(fc_grasp_search(same, SearchParams{}), InputError);
    // More than 65535 points cannot be packed into a grasp's 16-bit indices.
    const SurfacePoints base = torus(1000, 9);
    SurfacePoints many;
    while (many.size() < 65536) {
        many.positions.push_back(base.positions[many.size() % 1000]);
        many.normals.push_back(base.normals[many.normals.size() % 1000]);
    }
    try {
        fc_grasp_search(many, SearchParams{});
        ADD_FAILURE() << "65536 points accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "points");
    }
}

/// Expects fc_grasp_search to refuse `points` with exactly this subject and message.
void expect_search_error(const SurfacePoints& points, const std::string& subject,
                         const std::string& message) {
    try {
        fc_grasp_search(points, SearchParams{});
        ADD_FAILURE() << "accepted; expected " << subject << ": " << message;
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), subject);
        EXPECT_EQ(e.message(), message);
    }
}

TEST(Search, RejectsANonFinitePositionNamingThePoint) {
    SurfacePoints s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.positions[2] = Eigen::Vector3d(0.1, std::nan(""), 0.0);
    expect_search_error(
        s, "positions",
        "point 2 is at (0.1, nan, 0), which is not finite; positions must be finite");
    s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.positions[0] = Eigen::Vector3d(0.0, 0.0, -std::numeric_limits<double>::infinity());
    expect_search_error(
        s, "positions",
        "point 0 is at (0, 0, -inf), which is not finite; positions must be finite");
}

TEST(Search, RejectsAZeroOrNonFiniteNormalNamingThePoint) {
    SurfacePoints s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.normals[1] = Eigen::Vector3d::Zero();
    expect_search_error(
        s, "normals", "point 1 has the zero normal (0, 0, 0); normals must be inward unit vectors");
    s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.normals[3] = Eigen::Vector3d(std::nan(""), 0.0, 1.0);
    expect_search_error(s, "normals",
                        "point 3 has normal (nan, 0, 1), which is not finite; normals must be "
                        "finite inward unit vectors");
    s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.normals[0] = Eigen::Vector3d(0.0, std::numeric_limits<double>::infinity(), 0.0);
    expect_search_error(s, "normals",
                        "point 0 has normal (0, inf, 0), which is not finite; normals must be "
                        "finite inward unit vectors");
}

TEST(Search, RejectsNormalsFarFromUnitLength) {
    SurfacePoints s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.normals[3] = Eigen::Vector3d(0.0, 0.0, -1.0011);
    expect_search_error(s, "normals",
                        "point 3 has normal (0, 0, -1.0011) of length 1.0011; normals must be "
                        "inward unit vectors (length 1 within 0.001): normalise them first");
    s = tetrahedron_contacts(Eigen::Matrix3d::Identity());
    s.normals[2] = Eigen::Vector3d(0.0, 0.998, 0.0);
    expect_search_error(s, "normals",
                        "point 2 has normal (0, 0.998, 0) of length 0.998; normals must be inward "
                        "unit vectors (length 1 within 0.001): normalise them first");
}

TEST(Search, NearlyUnitNormalsAreRenormalised) {
    // Lengths 1 ± 0.0009 would widen or narrow the cones by about 0.3 degrees at θ = 10° if they
    // were used as given; renormalised, the run is the run on the unit normals, bit for bit.
    const SurfacePoints unit = torus(300, 42);
    SurfacePoints scaled = unit;
    for (std::size_t i = 0; i < scaled.size(); ++i) scaled.normals[i] *= i % 2 ? 0.9991 : 1.0009;
    SurfacePoints renormalised = scaled;
    for (Eigen::Vector3d& n : renormalised.normals) n /= n.norm();
    const SearchResult expected = fc_grasp_search(renormalised, params_with(3, 2));
    ASSERT_GT(expected.grasps.size(), 1000u);
    expect_same_grasps(expected.grasps, fc_grasp_search(scaled, params_with(3, 2)).grasps,
                       "normals of length 1 +- 0.0009");
}

TEST_F(TorusSearch, FirstGraspCountsFromTheCallersStart) {
    // The planner passes its entry as timed_from, so that the input's checks, the partition and
    // the threads' start count too; an hour earlier shows up as an hour.
    SearchParams p = params_with(2, 2);
    p.max_grasps = 10;
    p.timed_from = std::chrono::steady_clock::now() - std::chrono::hours(1);
    const SearchResult r = fc_grasp_search(*points_, p);
    ASSERT_EQ(r.grasps.size(), 10u);
    EXPECT_GE(r.stats.first_grasp_s, 3600.0);
    EXPECT_LE(r.stats.first_grasp_s, 3600.0 + r.stats.search_s + 1.0);
    // The default: the search's own start.
    p.timed_from = {};
    const SearchResult own = fc_grasp_search(*points_, p);
    EXPECT_GE(own.stats.first_grasp_s, 0.0);
    EXPECT_LE(own.stats.first_grasp_s, own.stats.search_s);
}

TEST(ParallelStart, RunsThePreludeThenTheBodyInTheArena) {
    std::atomic<int> prelude{0}, inside{-2};
    search_detail::ParallelStart start(2, [&] { prelude = 1; });
    ASSERT_TRUE(start.wait_prelude());
    EXPECT_EQ(prelude.load(), 1);
    start.run([&](tbb::task_arena& arena) {
        arena.execute([&] { inside = tbb::this_task_arena::current_thread_index(); });
        start.note_running();
    });
    start.wait();
    EXPECT_TRUE(start.running());
    EXPECT_GE(inside.load(), 0);  // a slot of the arena: the body ran in it
}

TEST(ParallelStart, RethrowsWhatThePreludeOrTheBodyThrew) {
    search_detail::ParallelStart bad_prelude(1, [] { throw std::runtime_error("prelude"); });
    EXPECT_FALSE(bad_prelude.wait_prelude());
    EXPECT_TRUE(bad_prelude.running());  // the caller stops taking cells
    EXPECT_THROW(bad_prelude.wait(), std::runtime_error);

    search_detail::ParallelStart bad_body(1);
    bad_body.run(
        [](tbb::task_arena& arena) { arena.execute([] { throw std::logic_error("body"); }); });
    EXPECT_THROW(bad_body.wait(), std::logic_error);

    // The caller's share throwing: the body is told to stop and waited for before it leaves.
    search_detail::ParallelStart guarded(1);
    std::atomic<bool> stop{false}, body_done{false};
    guarded.run([&](tbb::task_arena&) {
        while (!stop) std::this_thread::yield();
        body_done = true;
    });
    EXPECT_THROW(guarded.guarded([] { throw std::runtime_error("serial"); }, [&] { stop = true; }),
                 std::runtime_error);
    EXPECT_TRUE(body_done.load());

    // Never given a body: the destructor still joins.
    { search_detail::ParallelStart unused(1); }
}

}  // namespace
}  // namespace fcgrasp
