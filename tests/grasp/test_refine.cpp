// Refinement past concurrency, the concurrency LP, and the exact test's equilibrium forces.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "grasp/concurrency.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"
#include "grasp/quality.hpp"
#include "grasp/refine.hpp"
#include "grasp/search.hpp"
#include "tests/common/shapes.hpp"

namespace fcgrasp {
namespace {

using Vec3 = Eigen::Vector3d;
using Contacts = std::array<Vec3, 4>;

using test::ellipsoid;

Contacts gather(const std::vector<Vec3>& v, const ContactIndices& q) {
    return {v[q[0]], v[q[1]], v[q[2]], v[q[3]]};
}

PlanParams plain() {
    PlanParams p;
    p.search.depth = 3;
    p.hand.diversity = false;
    p.refine.enabled = false;
    p.output_grasps = 30;
    return p;
}

TEST(Refine, NearestNeighborsMatchBruteForce) {
    const SurfacePoints pts = ellipsoid(3, 400);
    const auto knn = nearest_neighbors(pts, 8);
    ASSERT_EQ(knn.size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); i += 7) {
        std::vector<std::pair<double, std::uint32_t>> all;
        for (std::uint32_t j = 0; j < pts.size(); ++j)
            if (j != i) all.emplace_back((pts.positions[j] - pts.positions[i]).squaredNorm(), j);
        std::sort(all.begin(), all.end());
        ASSERT_EQ(knn[i].size(), 8u);
        for (int k = 0; k < 8; ++k) EXPECT_EQ(knn[i][k], all[k].second) << "point " << i;
    }
}

// Every refined grasp passes the exact test, beats its seed, has the ε the kernel gives its
// contacts, respects the filter it was given, and the result does not depend on the threads.
TEST(Refine, MovesRaiseEpsilonUnderTheExactTestAndTheFilter) {
    const SurfacePoints pts = ellipsoid(5, 200);
    const PlanResult ranked = plan_grasps(pts, plain());
    ASSERT_EQ(ranked.grasps.size(), 30u);
    std::vector<ContactIndices> seeds;
    std::vector<double> eps;
    for (const PlannedGrasp& g : ranked.grasps) {
        seeds.push_back(g.indices);
        eps.push_back(g.epsilon);
    }
    // Forbid a band of points: no refined grasp may use one.
    const auto allowed = [&](const ContactIndices& q) {
        for (const std::uint32_t i : q)
            if (pts.positions[i].z() > 0.035) return false;
        return true;
    };
    RefineParams rp;
    RefineStats one_stats, two_stats;
    const auto one =
        refine_grasps(pts, ranked.frame, seeds, eps, rp, 10.0, 16, 1, allowed, {}, &one_stats);
    const auto two =
        refine_grasps(pts, ranked.frame, seeds, eps, rp, 10.0, 16, 2, allowed, {}, &two_stats);
    ASSERT_GT(one.size(), 3u) << "refinement improved almost nothing";
    ASSERT_EQ(one.size(), two.size());
    ForceClosureParams fc;
    QualityParams qp;
    for (std::size_t k = 0; k < one.size(); ++k) {
        EXPECT_EQ(one[k].indices, two[k].indices);
        EXPECT_EQ(one[k].epsilon, two[k].epsilon);
        const RefinedGrasp& r = one[k];
        EXPECT_TRUE(std::is_sorted(r.indices.begin(), r.indices.end()));
        EXPECT_GT(r.epsilon, eps[r.seed]);
        const auto x = gather(pts.positions, r.indices), n = gather(pts.normals, r.indices);
        EXPECT_TRUE(test_force_closure(x, n, ranked.frame, fc).force_closure);
        EXPECT_EQ(r.epsilon, ferrari_canny_epsilon(x, n, ranked.frame, qp));
        if (!allowed(seeds[r.seed])) continue;  // a seed may sit in the band itself
        EXPECT_TRUE(allowed(r.indices));
    }
    EXPECT_EQ(one_stats.improved, one.size());
    EXPECT_GT(one_stats.moves_tested, one.size());
}

// With refinement (the default) the best grasps are at least as good, refined ones are marked,
// no two written grasps are the same 4-set, and the output stays sorted by exact ε.
TEST(Refine, PlanWithRefinementIsNoWorseAndMarksItsGrasps) {
    const SurfacePoints pts = ellipsoid(7, 200);
    PlanParams off = plain();
    off.hand.diversity = true;
    PlanParams on = off;
    on.refine.enabled = true;
    const PlanResult a = plan_grasps(pts, off), b = plan_grasps(pts, on);
    ASSERT_EQ(a.grasps.size(), 30u);
    ASSERT_EQ(b.grasps.size(), 30u);
    EXPECT_GE(b.grasps[0].epsilon, a.grasps[0].epsilon);
    EXPECT_GE(b.grasps[14].epsilon, a.grasps[14].epsilon);
    EXPECT_GT(b.stats.refine.improved, 0u);
    std::set<ContactIndices> seen;
    int refined = 0;
    for (std::size_t i = 0; i < b.grasps.size(); ++i) {
        EXPECT_TRUE(seen.insert(b.grasps[i].indices).second);
        if (i > 0) {
            EXPECT_GE(b.grasps[i - 1].epsilon, b.grasps[i].epsilon);
        }
        refined += b.grasps[i].origin == GraspOrigin::kRefined;
        for (std::size_t j = 0; j < i; ++j)
            EXPECT_FALSE(similar_grasps(gather(pts.positions, b.grasps[i].indices),
                                        gather(pts.positions, b.grasps[j].indices),
                                        b.stats.diversity_distance));
    }
    EXPECT_GT(refined, 0);
    for (const PlannedGrasp& g : a.grasps) EXPECT_EQ(g.origin, GraspOrigin::kSearch);
    ASSERT_EQ(b.descriptions.size(), b.grasps.size());
    for (std::size_t i = 0; i < b.grasps.size(); ++i)
        if (b.grasps[i].origin == GraspOrigin::kSearch) {
            EXPECT_TRUE(b.descriptions[i].concurrency.has_value()) << i;
        }
}

// `output_grasps: 0` writes every grasp found and every refined one, each with its exact ε.
TEST(Refine, WritingAllKeepsEveryGraspAndTheRefinedOnes) {
    const SurfacePoints pts = ellipsoid(7, 200);
    PlanParams all = plain();
    all.output_grasps = 0;
    all.refine.enabled = true;
    const PlanResult r = plan_grasps(pts, all);
    EXPECT_GT(r.stats.refine.added, 0u);
    EXPECT_GT(r.stats.refine.random_seeds, 0u);
    // The random seeds are grasps the search did not find, ranked too.
    EXPECT_EQ(r.grasps.size(),
              r.stats.num_output_candidates + r.stats.refine.random_seeds + r.stats.refine.added);
    EXPECT_EQ(r.stats.ranking_exact_epsilon, r.stats.num_output_candidates);
    for (const PlannedGrasp& g : r.grasps) EXPECT_GT(g.epsilon, 0.0);
}

// The exact test's equilibrium: Σ f = 0, Σ (x - c) × f = 0, Σ |f| = 1, each f in its cone.
TEST(Refine, ExactTestForcesAreAnEquilibriumInsideTheCones) {
    const SurfacePoints pts = ellipsoid(9, 200);
    const PlanResult r = plan_grasps(pts, plain());
    ASSERT_FALSE(r.grasps.empty());
    for (std::size_t i = 0; i < r.grasps.size(); ++i) {
        const auto x = gather(pts.positions, r.grasps[i].indices);
        const auto n = gather(pts.normals, r.grasps[i].indices);
        const auto& f = r.descriptions[i].forces;
        Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
        double total = 0.0;
        for (int k = 0; k < 4; ++k) {
            force += f[k];
            torque += (x[k] - r.frame.center).cross(f[k]) / r.frame.length;
            total += f[k].norm();
            EXPECT_GE(f[k].normalized().dot(n[k]), std::cos(10.0 * M_PI / 180.0) - 1e-9);
            EXPECT_GT(f[k].norm(), 1e-6);
        }
        EXPECT_NEAR(total, 1.0, 1e-12);
        EXPECT_LT(force.norm(), 1e-9);
        EXPECT_LT(torque.norm(), 1e-9);
    }
}

// The concurrency LP against an oracle: its points pass the direct check, every search grasp
// (which comes with a certificate) is feasible, and for grasps it calls infeasible a dense search
// over candidate points finds none.
TEST(Concurrency, LpAgreesWithItsChecksAndASearchOfPoints) {
    const SurfacePoints pts = ellipsoid(11, 150);
    SearchParams sp;
    sp.depth = 3;
    const SearchResult found = fc_grasp_search(pts, sp);
    ASSERT_GT(found.grasps.size(), 50u);
    for (std::size_t k = 0; k < found.grasps.size(); k += found.grasps.size() / 50) {
        const auto x = gather(pts.positions, found.grasps[k].indices);
        const auto n = gather(pts.normals, found.grasps[k].indices);
        const auto c = concurrency_point(x, n, 10.0, 16);
        ASSERT_TRUE(c.has_value()) << "search grasp " << k;
        EXPECT_TRUE(is_concurrency_point(x, n, 10.0, 16, *c));
    }
    // Random force-closure 4-sets: some concurrent, some not (the pilot measured 3 to 35%).
    std::mt19937 rng(13);
    std::uniform_int_distribution<std::uint32_t> pick(0, pts.size() - 1);
    std::uniform_real_distribution<double> uni(-0.3, 0.3);
    const WrenchFrame frame = WrenchFrame::of(pts);
    ForceClosureParams fc;
    int closure = 0, concurrent = 0;
    while (closure < 60) {
        ContactIndices q = {pick(rng), pick(rng), pick(rng), pick(rng)};
        std::sort(q.begin(), q.end());
        if (std::adjacent_find(q.begin(), q.end()) != q.end()) continue;
        const auto x = gather(pts.positions, q), n = gather(pts.normals, q);
        if (!test_force_closure(x, n, frame, fc).force_closure) continue;
        ++closure;
        const auto c = concurrency_point(x, n, 10.0, 16);
        if (c) {
            ++concurrent;
            EXPECT_TRUE(is_concurrency_point(x, n, 10.0, 16, *c));
            continue;
        }
        // No point of a dense cloud around the grasp (and far out: near-parallel lines) works.
        for (int s = 0; s < 4000; ++s) {
            const Vec3 y = Vec3(uni(rng), uni(rng), uni(rng)) * (s % 4 == 0 ? 10.0 : 1.0);
            ASSERT_FALSE(is_concurrency_point(x, n, 10.0, 16, y)) << "the LP missed a point";
        }
    }
    EXPECT_GT(concurrent, 0);
    EXPECT_LT(concurrent, closure);
}

TEST(Refine, RejectsBadParameters) {
    for (const auto& [key, edit] : std::vector<std::pair<std::string, void (*)(RefineParams&)>>{
             {"grasp.refine_seeds", [](RefineParams& p) { p.seeds = 0; }},
             {"grasp.refine_neighbors", [](RefineParams& p) { p.neighbors = 65; }},
             {"grasp.refine_rounds", [](RefineParams& p) { p.rounds = 0; }},
             {"grasp.refine_random_tests_per_point",
              [](RefineParams& p) { p.random_tests_per_point = -1; }},
             {"grasp.refine_random_tests_per_point",
              [](RefineParams& p) { p.random_tests_per_point = std::nan(""); }}}) {
        RefineParams p;
        edit(p);
        try {
            p.validate();
            ADD_FAILURE() << "no error for " << key;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), key);
        }
    }
}

// Refinement's random seeds: refine_random_tests_per_point × points 4-sets tested; the best
// force-closure ones are ranked (origin random, exact ε, the exact test holds) and refined beside
// the search's best; 0 turns them off.
TEST(Refine, RandomSeedsAreTestedRankedAndRefined) {
    const SurfacePoints pts = ellipsoid(11, 300);
    PlanParams with = plain();
    with.refine.enabled = true;
    with.refine.seeds = 20;
    with.refine.random_tests_per_point = 50;  // 15,000 tests
    const PlanResult r = plan_grasps(pts, with);
    EXPECT_EQ(r.stats.refine.random_tests, 15000u);
    EXPECT_EQ(r.stats.refine.random_seeds, 20u);
    EXPECT_EQ(r.stats.refine.seeds, 40u);  // the search's 20 best and the 20 random ones
    const WrenchFrame frame = WrenchFrame::of(pts);
    ForceClosureParams fc;
    int random = 0;
    for (const PlannedGrasp& g : r.grasps) {
        if (g.origin != GraspOrigin::kRandom) continue;
        ++random;
        const Contacts x = gather(pts.positions, g.indices), n = gather(pts.normals, g.indices);
        EXPECT_TRUE(test_force_closure(x, n, frame, fc).force_closure);
        EXPECT_NEAR(g.epsilon, ferrari_canny_epsilon(x, n, frame, QualityParams{}), 1e-12);
    }
    // Some random seeds, or what refinement made of them, are among the best 30.
    int from_random = random;
    for (const PlannedGrasp& g : r.grasps) from_random += g.origin == GraspOrigin::kRefined;
    EXPECT_GT(from_random, 0);

    PlanParams without = with;
    without.refine.random_tests_per_point = 0;
    const PlanResult none = plan_grasps(pts, without);
    EXPECT_EQ(none.stats.refine.random_tests, 0u);
    EXPECT_EQ(none.stats.refine.random_seeds, 0u);
    EXPECT_EQ(none.stats.refine.seeds, 20u);
    for (const PlannedGrasp& g : none.grasps) EXPECT_NE(g.origin, GraspOrigin::kRandom);
    // The best written grasp with random seeds is at least as good: its seeds include the other's.
    ASSERT_FALSE(r.grasps.empty());
    ASSERT_FALSE(none.grasps.empty());
    EXPECT_GE(r.grasps[0].epsilon, none.grasps[0].epsilon);
}

}  // namespace
}  // namespace fcgrasp
