// Property: every grasp the search returns on random shapes passes the independent exact test.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"
#include "grasp/search.hpp"

namespace fcgrasp {
namespace {

/// Points on a random ellipsoid with axes a, b, c (inward normals = -gradient), sampled by
/// rejection of uniform directions (not area-uniform; any spread of points will do here).
SurfacePoints random_ellipsoid(std::uint64_t seed, int n) {
    std::mt19937_64 rng(seed);
    const auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    const Eigen::Vector3d axes(0.03 + 0.07 * uniform(), 0.03 + 0.07 * uniform(),
                               0.03 + 0.07 * uniform());
    SurfacePoints p;
    while (static_cast<int>(p.size()) < n) {
        const Eigen::Vector3d d(2 * uniform() - 1, 2 * uniform() - 1, 2 * uniform() - 1);
        if (d.norm() > 1.0 || d.norm() < 1e-3) continue;
        const Eigen::Vector3d u = d.normalized();
        const Eigen::Vector3d x = axes.cwiseProduct(u);
        p.positions.push_back(x);
        p.normals.push_back(-x.cwiseQuotient(axes.cwiseProduct(axes)).normalized());
    }
    return p;
}

TEST(SearchProperty, EveryReturnedGraspPassesTheExactTestOnRandomEllipsoids) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const SurfacePoints points = random_ellipsoid(seed, 100);
        PlanParams plan;
        plan.refine.enabled = false;  // the search's own grasps
        plan.refine.enabled = false;  // the search's own grasps
        plan.hand.diversity = false;  // every verified grasp is expected in the output
        plan.search.depth = 2;
        plan.search.samples_per_cell = 4;
        plan.search.seed = seed;
        plan.search.max_grasps = 300;  // the first 300 of the canonical order
        plan.output_grasps = 0;        // verify and rank every grasp found
        const PlanResult r = plan_grasps(points, plan);
        ASSERT_GT(r.stats.num_grasps, 10u) << "seed " << seed;
        EXPECT_EQ(r.stats.failed_certificate, 0u);
        EXPECT_EQ(r.stats.verified, r.stats.num_grasps);
        // The search certifies only directions inside the inscribed cones' inner circular cone
        // (SearchParams::certificate_cone_edges), so none fails the exact test by construction.
        EXPECT_EQ(r.stats.failed_verification, 0u) << "seed " << seed;
        EXPECT_EQ(r.grasps.size(), r.stats.num_grasps - r.stats.failed_verification);
        ForceClosureParams fc;
        for (const PlannedGrasp& g : r.grasps) {
            std::array<Eigen::Vector3d, 4> x, n;
            for (int k = 0; k < 4; ++k) {
                x[k] = points.positions[g.indices[k]];
                n[k] = points.normals[g.indices[k]];
            }
            ASSERT_TRUE(test_force_closure(x, n, r.frame, fc).force_closure);
            ASSERT_GT(g.epsilon, 0.0);
        }
        for (std::size_t i = 1; i < r.grasps.size(); ++i)
            ASSERT_GE(r.grasps[i - 1].epsilon, r.grasps[i].epsilon);
    }
}

/// The plan of the hand-filter tests: the search's own first 300 grasps of a shallow search, every
/// one returned (no refinement, no diversity), so that a filter's removals can be counted.
PlanParams filter_test_plan() {
    PlanParams plan;
    plan.refine.enabled = false;
    plan.hand.diversity = false;
    plan.search.depth = 2;
    plan.search.samples_per_cell = 4;
    plan.search.seed = 1;
    plan.search.max_grasps = 300;
    plan.output_grasps = 0;
    return plan;
}

TEST(SearchProperty, GraspsOnNormalsFacingTheirSensorAreRemoved) {
    const SurfacePoints points = random_ellipsoid(1, 100);
    PlanParams plan = filter_test_plan();
    const PlanResult all = plan_grasps(points, plan);
    ASSERT_GT(all.stats.num_grasps, 10u);
    // Mark every third point as observed with a normal facing its sensor.
    std::vector<std::uint8_t> facing(points.size(), 0);
    for (std::size_t i = 0; i < facing.size(); i += 3) facing[i] = 1;
    const PlanResult kept = plan_grasps(points, plan, {}, facing);
    std::uint64_t expected_removed = 0;
    for (const PlannedGrasp& g : all.grasps) {
        bool on_marked = false;
        for (int f = 0; f < 4; ++f) on_marked = on_marked || facing[g.indices[f]];
        expected_removed += on_marked;
    }
    EXPECT_GT(kept.stats.removed_facing_sensor, 0u);
    EXPECT_EQ(kept.stats.num_output_candidates,
              all.stats.num_output_candidates - kept.stats.removed_facing_sensor);
    for (const PlannedGrasp& g : kept.grasps)
        for (int f = 0; f < 4; ++f) EXPECT_EQ(facing[g.indices[f]], 0);
    EXPECT_EQ(kept.grasps.size() + expected_removed, all.grasps.size());
}

// Doubtful orientations (kPointDoubtfulOrientation) are removed after facing-sensor points, each
// grasp counted by the first flag it meets, and no written grasp touches a flagged point.
TEST(SearchProperty, GraspsOnDoubtfulOrientationsAreRemovedAfterFacingSensor) {
    const SurfacePoints points = random_ellipsoid(2, 100);
    PlanParams plan = filter_test_plan();
    const PlanResult all = plan_grasps(points, plan);
    ASSERT_GT(all.stats.num_grasps, 10u);
    std::vector<std::uint8_t> flags(points.size(), 0);
    for (std::size_t i = 0; i < flags.size(); i += 5) flags[i] |= kPointDoubtfulOrientation;
    for (std::size_t i = 0; i < flags.size(); i += 7) flags[i] |= kPointFacingSensor;
    const PlanResult kept = plan_grasps(points, plan, {}, flags);
    std::uint64_t facing = 0, doubtful = 0;
    for (const PlannedGrasp& g : all.grasps) {
        std::uint8_t any = 0;
        for (int f = 0; f < 4; ++f) any |= flags[g.indices[f]];
        if (any & kPointFacingSensor) {
            ++facing;
        } else if (any & kPointDoubtfulOrientation) {
            ++doubtful;
        }
    }
    EXPECT_GT(doubtful, 0u);
    EXPECT_EQ(kept.stats.removed_facing_sensor, facing);
    EXPECT_EQ(kept.stats.removed_doubtful_orientation, doubtful);
    for (const PlannedGrasp& g : kept.grasps)
        for (int f = 0; f < 4; ++f) EXPECT_EQ(flags[g.indices[f]], 0);
    EXPECT_EQ(kept.grasps.size() + facing + doubtful, all.grasps.size());
}

// Inferred points (kPointInferred): a grasp with fewer observed contacts than
// hand.min_observed_contacts is removed and counted; 0 keeps them all.
TEST(SearchProperty, GraspsWithTooFewObservedContactsAreRemoved) {
    const SurfacePoints points = random_ellipsoid(3, 100);
    PlanParams plan = filter_test_plan();
    std::vector<std::uint8_t> flags(points.size(), 0);
    for (std::size_t i = 0; i < flags.size(); ++i)
        if (i % 3 != 0) flags[i] = kPointInferred;  // two thirds inferred
    for (const int min_observed : {0, 1, 2}) {
        SCOPED_TRACE(min_observed);
        plan.hand.min_observed_contacts = min_observed;
        const PlanResult all = plan_grasps(points, plan);
        const PlanResult kept = plan_grasps(points, plan, {}, flags);
        std::uint64_t expected = 0;
        for (const PlannedGrasp& g : all.grasps) {
            int observed = 0;
            for (int f = 0; f < 4; ++f) observed += flags[g.indices[f]] ? 0 : 1;
            expected += observed < min_observed;
        }
        if (min_observed > 0) {
            EXPECT_GT(expected, 0u);
        }
        EXPECT_EQ(kept.stats.removed_too_few_observed, expected);
        EXPECT_EQ(kept.grasps.size() + expected, all.grasps.size());
        for (const PlannedGrasp& g : kept.grasps) {
            int observed = 0;
            for (int f = 0; f < 4; ++f) observed += flags[g.indices[f]] ? 0 : 1;
            EXPECT_GE(observed, min_observed);
        }
    }
}

// Contacts on edges (kPointOnEdge, hand.max_surface_variation): a grasp with one is removed and
// counted, after the inferred-contact filter; the rest are kept.
TEST(SearchProperty, GraspsWithAContactOnAnEdgeAreRemoved) {
    const SurfacePoints points = random_ellipsoid(2, 100);
    PlanParams plan = filter_test_plan();
    const PlanResult all = plan_grasps(points, plan);
    std::vector<std::uint8_t> flags(points.size(), 0);
    for (std::size_t i = 0; i < flags.size(); i += 6) flags[i] |= kPointOnEdge;
    const PlanResult kept = plan_grasps(points, plan, {}, flags);
    std::uint64_t on_edge = 0;
    for (const PlannedGrasp& g : all.grasps) {
        bool edge = false;
        for (int f = 0; f < 4; ++f) edge |= (flags[g.indices[f]] & kPointOnEdge) != 0;
        on_edge += edge;
    }
    EXPECT_GT(on_edge, 0u);
    EXPECT_EQ(kept.stats.removed_on_edge, on_edge);
    EXPECT_EQ(kept.grasps.size() + on_edge, all.grasps.size());
    for (const PlannedGrasp& g : kept.grasps)
        for (int f = 0; f < 4; ++f) EXPECT_EQ(flags[g.indices[f]], 0);
}

// The edge limit rises with the points' noise floor: 4 times their median variation.
TEST(EdgeLimit, IsTheLimitOrFourTimesTheMedian) {
    EXPECT_EQ(edge_limit(0.04, {0.001f, 0.002f, 0.0f, 0.2f, 0.003f}), 0.04);
    EXPECT_NEAR(edge_limit(0.04, {0.02f, 0.03f, 0.01f, 0.3f, 0.025f}), 4 * 0.025, 1e-7);
    EXPECT_NEAR(edge_limit(0.04, {0.2f, 0.2f, 0.2f}), 1.0 / 3.0, 1e-12);
    EXPECT_EQ(edge_limit(0.0, {0.2f, 0.2f}), 0.0);  // off stays off
    EXPECT_EQ(edge_limit(0.04, {}), 0.04);
}

// One total order (issue 10): score = ε × inferred_weight^num_inferred. The exact top N by score
// equals the first N of every grasp's score sorted, for the collecting and the streaming ranking,
// and a weight below 1 changes the order (it is not ε's order).
TEST(SearchProperty, RankingByScoreWeighsInferredContacts) {
    const SurfacePoints points = random_ellipsoid(7, 150);
    std::vector<std::uint8_t> flags(points.size(), 0);
    for (std::size_t i = 0; i < flags.size(); ++i)
        if (i % 2 == 1) flags[i] = kPointInferred;
    PlanParams all;
    all.refine.enabled = false;
    all.hand.diversity = false;
    all.hand.min_observed_contacts = 0;
    all.hand.inferred_weight = 0.5;
    all.search.depth = 2;
    all.search.samples_per_cell = 4;
    all.output_grasps = 0;
    const PlanResult full = plan_grasps(points, all, {}, flags);
    ASSERT_GT(full.grasps.size(), 500u);
    const auto inferred = [&](const PlannedGrasp& g) {
        int k = 0;
        for (int f = 0; f < 4; ++f) k += flags[g.indices[f]] ? 1 : 0;
        return k;
    };
    bool order_differs = false;
    for (std::size_t i = 0; i < full.grasps.size(); ++i) {
        const PlannedGrasp& g = full.grasps[i];
        EXPECT_DOUBLE_EQ(g.weight, std::pow(0.5, inferred(g)));
        if (i > 0) {
            ASSERT_GE(full.grasps[i - 1].score(), g.score());
            order_differs |= full.grasps[i - 1].epsilon < g.epsilon;
        }
    }
    EXPECT_TRUE(order_differs);
    for (const PlanParams::Stream stream :
         {PlanParams::Stream::kNever, PlanParams::Stream::kAlways}) {
        PlanParams top = all;
        top.output_grasps = 20;
        top.stream = stream;
        const PlanResult best = plan_grasps(points, top, {}, flags);
        EXPECT_TRUE(best.stats.ranking_exact);
        ASSERT_EQ(best.grasps.size(), 20u);
        for (std::size_t i = 0; i < 20; ++i) {
            EXPECT_EQ(best.grasps[i].indices, full.grasps[i].indices) << i;
            EXPECT_DOUBLE_EQ(best.grasps[i].score(), full.grasps[i].score()) << i;
        }
    }
    // Weight 1 is ε's order.
    all.hand.inferred_weight = 1.0;
    const PlanResult plain = plan_grasps(points, all, {}, flags);
    for (std::size_t i = 1; i < plain.grasps.size(); ++i)
        ASSERT_GE(plain.grasps[i - 1].epsilon, plain.grasps[i].epsilon);
}

// The lazy ranking (bounds refined best first) must give exactly the first N of the complete
// ranking (every grasp's exact ε, sorted), for any N and thread count, and say it is exact.
TEST(SearchProperty, RankingOfTheTopFewIsTheExactTopByEpsilon) {
    for (const std::uint32_t seed : {7u, 3u}) {
        const SurfacePoints points = random_ellipsoid(seed, 150);
        PlanParams all;
        all.refine.enabled = false;  // the ranking alone
        all.refine.enabled = false;  // the ranking alone
        all.hand.diversity = false;
        all.search.depth = 2;
        all.search.samples_per_cell = 4;
        all.output_grasps = 0;
        const PlanResult full = plan_grasps(points, all);
        ASSERT_GT(full.grasps.size(), 500u);
        for (std::size_t i = 1; i < full.grasps.size(); ++i)
            ASSERT_GE(full.grasps[i - 1].epsilon, full.grasps[i].epsilon);
        for (const std::uint64_t n : {1u, 10u, 100u}) {
            for (const int threads : {1, 2}) {
                PlanParams top = all;
                top.output_grasps = n;
                top.search.threads = threads;
                const PlanResult best = plan_grasps(points, top);
                EXPECT_TRUE(best.stats.ranking_exact);
                ASSERT_EQ(best.grasps.size(), n);
                // The proof did not need every exact ε.
                EXPECT_LT(best.stats.ranking_exact_epsilon, full.grasps.size());
                for (std::size_t i = 0; i < n; ++i) {
                    EXPECT_EQ(best.grasps[i].indices, full.grasps[i].indices)
                        << "seed " << seed << " N " << n << " rank " << i;
                    EXPECT_EQ(best.grasps[i].epsilon, full.grasps[i].epsilon);
                    EXPECT_GT(best.grasps[i].epsilon, 0.0);
                }
            }
        }
    }
}

TEST(SearchProperty, RandomBaselineFindsOnlyForceClosureGrasps) {
    const SurfacePoints points = random_ellipsoid(3, 200);
    PlanParams plan;
    plan.refine.enabled = false;  // the search's own grasps
    plan.method = SearchMethod::kRandom;
    plan.hand.diversity = false;
    plan.max_tests = 2000;
    plan.output_grasps = 0;
    const PlanResult r = plan_grasps(points, plan);
    EXPECT_EQ(r.stats.random_tests, 2000u);
    ASSERT_GT(r.grasps.size(), 0u);
    ForceClosureParams fc;
    for (const PlannedGrasp& g : r.grasps) {
        std::array<Eigen::Vector3d, 4> x, n;
        for (int k = 0; k < 4; ++k) {
            x[k] = points.positions[g.indices[k]];
            n[k] = points.normals[g.indices[k]];
        }
        EXPECT_TRUE(test_force_closure(x, n, r.frame, fc).force_closure);
        EXPECT_FALSE(g.certificate.has_value());
    }
}

}  // namespace
}  // namespace fcgrasp

namespace fcgrasp {
namespace {

std::array<Eigen::Vector3d, 4> contacts_of(const SurfacePoints& p, const ContactIndices& q) {
    return {p.positions[q[0]], p.positions[q[1]], p.positions[q[2]], p.positions[q[3]]};
}

// Diversity: the output is the greedy selection, in exact ε order, of grasps not similar to a
// better selected one; the stopping rule must not change it.
TEST(SearchProperty, DiverseTopFewIsTheGreedySelectionOfTheFullRanking) {
    const SurfacePoints points = random_ellipsoid(7, 100);
    PlanParams all;
    all.refine.enabled = false;  // the ranking alone
    all.hand.diversity = false;
    all.search.depth = 1;
    all.search.samples_per_cell = 4;
    all.output_grasps = 0;
    const PlanResult full = plan_grasps(points, all);
    ASSERT_GT(full.grasps.size(), 30u);
    const double d = 0.15 * points_diagonal(points);
    std::vector<ContactIndices> expected;
    for (const PlannedGrasp& g : full.grasps) {
        if (expected.size() == 10) break;
        bool close = false;
        for (const ContactIndices& e : expected)
            close =
                close || similar_grasps(contacts_of(points, g.indices), contacts_of(points, e), d);
        if (!close) expected.push_back(g.indices);
    }
    PlanParams top = all;
    top.hand.diversity = true;
    top.hand.diversity_distance = d;
    top.output_grasps = 10;
    const PlanResult best = plan_grasps(points, top);
    EXPECT_GT(best.stats.removed_diversity, 0u);
    for (std::size_t i = 0; i < best.grasps.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
            EXPECT_FALSE(similar_grasps(contacts_of(points, best.grasps[i].indices),
                                        contacts_of(points, best.grasps[j].indices), d));
    EXPECT_TRUE(best.stats.ranking_exact);
    ASSERT_EQ(best.grasps.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i)
        EXPECT_EQ(best.grasps[i].indices, expected[i]) << i;
}

// Diversity's rule: two grasps are similar when they differ in at most one contact's
// neighbourhood, i.e. three contacts pair up one-to-one within the distance.
TEST(SearchProperty, SimilarGraspsShareThreeContacts) {
    const std::array<Eigen::Vector3d, 4> a = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                              Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)};
    auto b = a;
    std::swap(b[0], b[3]);  // the same contacts in another order
    EXPECT_TRUE(similar_grasps(a, b, 1e-9));
    b[1] = Eigen::Vector3d(5, 5, 5);  // one contact elsewhere: still the same grasp but one finger
    EXPECT_TRUE(similar_grasps(a, b, 1e-9));
    EXPECT_TRUE(similar_grasps(b, a, 1e-9));
    b[2] += Eigen::Vector3d(0.05, 0, 0);  // a second contact moved by 0.05
    EXPECT_TRUE(similar_grasps(a, b, 0.06));
    EXPECT_FALSE(similar_grasps(a, b, 0.04));
    auto c = a;
    c[1] = Eigen::Vector3d(5, 5, 5);
    c[2] = Eigen::Vector3d(-5, 5, 5);  // two contacts elsewhere: a different grasp
    EXPECT_FALSE(similar_grasps(a, c, 0.5));
    auto d = a;
    d[1] = d[0];
    d[2] = d[0];  // three contacts of d near a's first: one-to-one, only two pairs
    EXPECT_FALSE(similar_grasps(a, d, 0.5));
}

}  // namespace
}  // namespace fcgrasp
