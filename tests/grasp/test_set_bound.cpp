// The proven bound of a set of contacts (grasp/set_bound.hpp), by brute force: no 4 of a set ever
// score above its bound, with or without a centre, with marks; a ring's bound is the friction's
// torque worked out by hand; and the streaming plan that skips by it writes the same grasps as
// the plan that enumerates everything.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/numeric.hpp"
#include "grasp/planner.hpp"
#include "grasp/quality.hpp"
#include "grasp/set_bound.hpp"
#include "tests/common/shapes.hpp"

namespace fcgrasp {
namespace {

using Vec3 = Eigen::Vector3d;

/// The largest score ε × w^inferred of the 4-sets of `members` a filter would keep.
double best_score(const SurfacePoints& pts, const std::vector<std::uint32_t>& members,
                  const WrenchFrame& frame, const QualityParams& qp,
                  const std::vector<std::uint8_t>& usable, const std::vector<std::uint8_t>& seen,
                  double weight, int min_observed) {
    double best = 0.0;
    const std::size_t n = members.size();
    for (std::size_t a = 0; a < n; ++a)
        for (std::size_t b = a + 1; b < n; ++b)
            for (std::size_t c = b + 1; c < n; ++c)
                for (std::size_t d = c + 1; d < n; ++d) {
                    const std::uint32_t q[4] = {members[a], members[b], members[c], members[d]};
                    std::array<Vec3, 4> x, nn;
                    int observed = 0;
                    bool ok = true;
                    double w = 1.0;
                    for (int k = 0; k < 4; ++k) {
                        x[k] = pts.positions[q[k]];
                        nn[k] = pts.normals[q[k]];
                        ok = ok && usable[q[k]];
                        if (seen[q[k]])
                            ++observed;
                        else
                            w *= weight;
                    }
                    if (!ok || observed < min_observed) continue;
                    best = std::max(best, w * ferrari_canny_epsilon(x, nn, frame, qp));
                }
    return best;
}

TEST(SetBound, NoFourContactsOfASetScoreAboveItsBound) {
    std::mt19937 rng(7);
    QualityParams qp;
    int closures = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const SurfacePoints pts = trial % 2 ? test::ellipsoid(100 + trial, 40)
                                            : test::torus_points(40, 200 + trial, 0.1, 0.04);
        qp.half_angle_deg = 5.0 + 5.0 * (trial % 5);
        const WrenchFrame frame = WrenchFrame::of(pts);
        std::vector<std::uint8_t> usable(pts.size(), 1), seen(pts.size(), 1);
        const bool marked = trial % 3 == 0;
        if (marked)
            for (std::size_t i = 0; i < pts.size(); ++i) {
                usable[i] = rng() % 5 != 0;
                seen[i] = rng() % 2 != 0;
            }
        const int min_observed = marked ? 1 : 0;
        const SetBound bound(pts, frame, qp.half_angle_deg, usable, seen, 0.8, min_observed);
        for (int s = 0; s < 6; ++s) {
            std::vector<std::uint32_t> members(pts.size());
            for (std::uint32_t i = 0; i < members.size(); ++i) members[i] = i;
            std::shuffle(members.begin(), members.end(), rng);
            members.resize(5 + rng() % 5);
            std::sort(members.begin(), members.end());
            const double best =
                best_score(pts, members, frame, qp, usable, seen, 0.8, min_observed);
            closures += best > 0.0;
            const Vec3 centre = pts.positions[members[0]] * 0.3;
            const double plain = bound(members);
            const double centred = bound(members, &centre);
            EXPECT_GE(plain, best) << "trial " << trial;
            EXPECT_GE(centred, best) << "trial " << trial;
            EXPECT_LE(centred, plain);  // more directions, never a looser bound
        }
    }
    EXPECT_GT(closures, 60);  // the brute force had force-closure sets to bound
}

TEST(SetBound, ARingAboutItsCentreIsBoundByItsFrictionTorque) {
    // 12 contacts on a circle of radius r about c = (0.3, 0.1, 0.2), tilted, normals at c: forces
    // through c resist a torque about the ring's axis only through friction, at most sin θ · r
    // per unit force; the frame's length L scales torques. The axis is off the world's axes.
    const Vec3 c(0.3, 0.1, 0.2);
    const Vec3 axis = Vec3(1.0, 2.0, 0.5).normalized();
    const Vec3 e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
    const double r = 0.05;
    SurfacePoints ring;
    for (int k = 0; k < 12; ++k) {
        const double a = 2.0 * detail::kPi * k / 12.0;
        const Vec3 out = std::cos(a) * e1 + std::sin(a) * e2;
        ring.positions.push_back(c + r * out);
        ring.normals.push_back(-out);
    }
    // Points of another object 0.2 m away, not in the set: the frame's centre is off the ring's.
    for (int k = 0; k < 12; ++k) {
        ring.positions.push_back(ring.positions[k] + Vec3(0.2, 0.0, 0.0));
        ring.normals.push_back(ring.normals[k]);
    }
    const WrenchFrame frame = WrenchFrame::of(ring);
    const double theta = 10.0 * detail::kPi / 180.0;
    const SetBound bound(ring, frame, 10.0, {}, {}, 1.0, 0);
    std::vector<std::uint32_t> all(12);
    for (std::uint32_t i = 0; i < 12; ++i) all[i] = i;
    const double by_hand = std::sin(theta) * r / frame.length;
    // Axis of the torque among the 26 centred directions: within 35° of the ring's axis at most,
    // so the bound is at most the friction torque over cos 35°, and far below 1.
    const double centred = bound(all, &c);
    EXPECT_LE(centred, by_hand / std::cos(35.0 * detail::kPi / 180.0) + 1e-9);
    QualityParams qp;
    EXPECT_GE(centred, best_score(ring, all, frame, qp, std::vector<std::uint8_t>(24, 1),
                                  std::vector<std::uint8_t>(24, 1), 1.0, 0));
    EXPECT_LE(centred, bound(all));
}

TEST(SetBound, SetsWithNoWritableGraspAreBoundByZero) {
    const SurfacePoints pts = test::ellipsoid(3, 10);
    const WrenchFrame frame = WrenchFrame::of(pts);
    std::vector<std::uint32_t> all(10);
    for (std::uint32_t i = 0; i < 10; ++i) all[i] = i;
    std::vector<std::uint8_t> usable(10, 0);
    usable[0] = usable[1] = usable[2] = 1;  // three usable points: no 4-set
    EXPECT_EQ(SetBound(pts, frame, 10.0, usable, {}, 0.8, 0)(all), 0.0);
    // Every point inferred, and a grasp needs an observed contact.
    EXPECT_EQ(SetBound(pts, frame, 10.0, {}, std::vector<std::uint8_t>(10, 0), 0.8, 1)(all), 0.0);
    // Inferred points only, none required: the weight 0.8^4 scales the unmarked bound.
    const double unmarked = SetBound(pts, frame, 10.0, {}, {}, 0.8, 0)(all);
    EXPECT_NEAR(SetBound(pts, frame, 10.0, {}, std::vector<std::uint8_t>(10, 0), 0.8, 0)(all),
                unmarked * 0.8 * 0.8 * 0.8 * 0.8, 1e-12);
    EXPECT_THROW(SetBound(pts, frame, 10.0, std::vector<std::uint8_t>(3, 1), {}, 0.8, 0),
                 InputError);
}

PlanParams streamed(bool diversity, int threads, bool prune) {
    PlanParams p;
    p.search.depth = 3;
    p.search.threads = threads;
    p.hand.diversity = diversity;
    p.output_grasps = 50;
    p.stream = PlanParams::Stream::kAlways;
    p.prune = prune;
    return p;
}

TEST(PrunedPlan, WritesWhatTheExhaustiveStreamingPlanWrites) {
    // The paper's torus shape, where many axes meet on the core circle: most cells and samples
    // are bounded below the threshold once the first grasps are in.
    const SurfacePoints pts = test::torus_points(500, 11, 0.1, 0.04);
    for (bool diversity : {false, true})
        for (bool refine : {false, true}) {
            PlanParams full = streamed(diversity, 2, false);
            full.refine.enabled = refine;
            full.max_candidates = 1000;  // memory pruning and revisits too
            const PlanResult expected = plan_grasps(pts, full);
            ASSERT_EQ(expected.grasps.size(), 50u);
            EXPECT_EQ(expected.stats.search.cells_bounded + expected.stats.search.samples_bounded,
                      0u);
            for (int threads : {1, 2}) {
                PlanParams p = streamed(diversity, threads, true);
                p.refine.enabled = refine;
                p.max_candidates = 1000;
                const PlanResult got = plan_grasps(pts, p);
                const std::string what = "diversity " + std::to_string(diversity) + ", refine " +
                                         std::to_string(refine) + ", threads " +
                                         std::to_string(threads);
                EXPECT_GT(got.stats.search.cells_bounded + got.stats.search.samples_bounded, 0u)
                    << what;
                EXPECT_LT(got.stats.search.raw_found, expected.stats.search.raw_found) << what;
                EXPECT_TRUE(got.stats.ranking_exact) << what;
                ASSERT_EQ(got.grasps.size(), expected.grasps.size()) << what;
                for (std::size_t i = 0; i < got.grasps.size(); ++i) {
                    EXPECT_EQ(got.grasps[i].indices, expected.grasps[i].indices)
                        << what << " " << i;
                    EXPECT_EQ(got.grasps[i].epsilon, expected.grasps[i].epsilon)
                        << what << " " << i;
                }
            }
        }
}

TEST(MaxSampleMembers, BoundsTheWorkReproduciblyAndFindsOnlyTheSearchsGrasps) {
    const SurfacePoints pts = test::torus_points(500, 11, 0.1, 0.04);
    SearchParams sp;
    sp.depth = 3;
    const SearchResult all = fc_grasp_search(pts, sp);
    sp.max_sample_members = 12;
    const SearchResult capped = fc_grasp_search(pts, sp);
    sp.threads = 1;
    const SearchResult one = fc_grasp_search(pts, sp);
    ASSERT_GT(capped.grasps.size(), 100u);
    EXPECT_LT(capped.stats.raw_found, all.stats.raw_found / 2);
    // The same on one thread as on all; every capped grasp a grasp of the whole search (a 4-set
    // of a subset of a sample's members is a 4-set of its members).
    ASSERT_EQ(one.grasps.size(), capped.grasps.size());
    std::vector<ContactIndices> every;
    for (const FoundGrasp& g : all.grasps) every.push_back(g.indices);
    std::sort(every.begin(), every.end());
    for (std::size_t i = 0; i < capped.grasps.size(); ++i) {
        EXPECT_EQ(one.grasps[i].indices, capped.grasps[i].indices);
        EXPECT_TRUE(std::binary_search(every.begin(), every.end(), capped.grasps[i].indices));
    }
    sp.max_sample_members = 3;
    EXPECT_THROW(fc_grasp_search(pts, sp), InputError);
}

}  // namespace
}  // namespace fcgrasp
