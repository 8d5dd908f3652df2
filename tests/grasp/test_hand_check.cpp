// The planner with a hand predicate (PlanParams::hand_check, issue 27): the written top N is the
// exact top N among the grasps the hand accepts, by an oracle (every grasp of the collecting
// plan, filtered by the predicate), streamed or collected, pruned or not, on 1 and 2 threads;
// with refinement and diversity every written grasp is accepted; require_hand_feasible false
// writes what a run without a hand writes, each with its placement; a hand that accepts nothing
// leaves no grasp and counts its refusals by cause.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <vector>

#include "grasp/hand_check.hpp"
#include "grasp/planner.hpp"
#include "tests/common/shapes.hpp"

namespace fcgrasp {
namespace {

/// A hash of the contacts' coordinates (order-free: the sum of each contact's hash).
std::uint64_t contact_hash(const std::array<Eigen::Vector3d, 4>& p) {
    std::uint64_t h = 0;
    for (const Eigen::Vector3d& x : p) {
        std::uint64_t c = 0x9E3779B97F4A7C15ull;
        for (int k = 0; k < 3; ++k) {
            double v = x[k];
            std::uint64_t bits;
            std::memcpy(&bits, &v, sizeof bits);
            c ^= bits + 0x9E3779B97F4A7C15ull + (c << 6) + (c >> 2);
        }
        c ^= c >> 33;
        c *= 0xFF51AFD7ED558CCDull;
        c ^= c >> 33;
        h += c;
    }
    return h;
}

/// A stand-in hand: accepts a pseudo-random two thirds of the grasps, uncorrelated with ε, and
/// refuses the rest with a cause from the hash; it counts its calls.
struct FakeHand {
    std::shared_ptr<std::atomic<std::uint64_t>> calls =
        std::make_shared<std::atomic<std::uint64_t>>(0);
    static bool accepts(const std::array<Eigen::Vector3d, 4>& p) {
        return contact_hash(p) % 3 != 0;
    }
    HandCheck check() const {
        auto counter = calls;
        return [counter](const std::array<Eigen::Vector3d, 4>& p,
                         const std::array<Eigen::Vector3d, 4>&) {
            ++*counter;
            HandPlacement h;
            const std::uint64_t v = contact_hash(p);
            h.cause = v % 3 != 0 ? HandPlacement::kFeasible
                                 : static_cast<HandPlacement::Cause>(1 + (v >> 8) % 4);
            h.joints.assign(16, 0.25);
            return h;
        };
    }
};

std::array<Eigen::Vector3d, 4> contacts(const SurfacePoints& pts, const PlannedGrasp& g) {
    return {pts.positions[g.indices[0]], pts.positions[g.indices[1]], pts.positions[g.indices[2]],
            pts.positions[g.indices[3]]};
}

PlanParams base(int threads) {
    PlanParams p;
    p.search.depth = 3;
    p.search.threads = threads;
    p.hand.diversity = false;
    p.refine.enabled = false;
    p.output_grasps = 50;
    return p;
}

TEST(HandCheck, WritesTheExactTopNAmongAcceptedGrasps) {
    const SurfacePoints pts = test::torus_points(500, 11, 0.1, 0.04);
    // The oracle: every grasp, best first, those the hand accepts.
    PlanParams all = base(2);
    all.output_grasps = 0;
    const PlanResult every = plan_grasps(pts, all);
    std::vector<PlannedGrasp> expected;
    for (const PlannedGrasp& g : every.grasps)
        if (FakeHand::accepts(contacts(pts, g)) && expected.size() < 50) expected.push_back(g);
    ASSERT_EQ(expected.size(), 50u);
    // The hand refuses some of the unconstrained top 50: the test can tell.
    PlanParams top = base(2);
    const PlanResult plain = plan_grasps(pts, top);
    int refused = 0;
    for (const PlannedGrasp& g : plain.grasps) refused += !FakeHand::accepts(contacts(pts, g));
    ASSERT_GT(refused, 5);

    struct Mode {
        const char* name;
        PlanParams::Stream stream;
        bool prune;
    };
    for (const Mode m : {Mode{"collecting", PlanParams::Stream::kNever, false},
                         Mode{"streaming", PlanParams::Stream::kAlways, false},
                         Mode{"streaming, pruned", PlanParams::Stream::kAlways, true}})
        for (int threads : {1, 2}) {
            FakeHand hand;
            PlanParams p = base(threads);
            p.stream = m.stream;
            p.prune = m.prune;
            p.max_candidates = 1000;  // tightenings and revisits in the streaming plan
            p.hand_check = hand.check();
            const PlanResult got = plan_grasps(pts, p);
            const std::string what = std::string(m.name) + ", threads " + std::to_string(threads);
            ASSERT_EQ(got.grasps.size(), expected.size()) << what;
            for (std::size_t i = 0; i < got.grasps.size(); ++i) {
                EXPECT_EQ(got.grasps[i].indices, expected[i].indices) << what << " " << i;
                ASSERT_TRUE(got.grasps[i].hand) << what << " " << i;
                EXPECT_TRUE(got.grasps[i].hand->feasible()) << what << " " << i;
            }
            const PlanStats& st = got.stats;
            std::uint64_t counted = 0;
            for (const std::uint64_t c : st.hand) counted += c;
            EXPECT_EQ(counted, st.hand_checked) << what;
            EXPECT_GE(st.hand[HandPlacement::kFeasible], 50u) << what;
            EXPECT_GT(st.hand_checked - st.hand[HandPlacement::kFeasible], 0u) << what;
            // Lazily: the hand sees the top of the ranking, not the grasps found.
            EXPECT_LT(hand.calls->load(), st.num_grasps / 10) << what;
        }
}

TEST(HandCheck, RefinedAndDiverseGraspsAreAcceptedOnesToo) {
    const SurfacePoints pts = test::torus_points(500, 11, 0.1, 0.04);
    for (auto stream : {PlanParams::Stream::kNever, PlanParams::Stream::kAlways}) {
        FakeHand hand;
        PlanParams p = base(2);
        p.stream = stream;
        p.hand.diversity = true;
        p.refine.enabled = true;
        p.hand_check = hand.check();
        const PlanResult got = plan_grasps(pts, p);
        ASSERT_EQ(got.grasps.size(), 50u);
        int refined = 0;
        for (const PlannedGrasp& g : got.grasps) {
            EXPECT_TRUE(FakeHand::accepts(contacts(pts, g)));
            ASSERT_TRUE(g.hand);
            EXPECT_TRUE(g.hand->feasible());
            refined += g.origin == GraspOrigin::kRefined;
        }
        EXPECT_GT(refined, 0);
    }
}

TEST(HandCheck, NotRequiredWritesTheRunWithoutAHandWithPlacements) {
    const SurfacePoints pts = test::torus_points(500, 11, 0.1, 0.04);
    const PlanResult plain = plan_grasps(pts, base(2));
    FakeHand hand;
    PlanParams p = base(2);
    p.hand_check = hand.check();
    p.require_hand_feasible = false;
    const PlanResult got = plan_grasps(pts, p);
    ASSERT_EQ(got.grasps.size(), plain.grasps.size());
    int infeasible = 0;
    for (std::size_t i = 0; i < got.grasps.size(); ++i) {
        EXPECT_EQ(got.grasps[i].indices, plain.grasps[i].indices) << i;
        ASSERT_TRUE(got.grasps[i].hand) << i;
        EXPECT_EQ(got.grasps[i].hand->feasible(), FakeHand::accepts(contacts(pts, got.grasps[i])));
        infeasible += !got.grasps[i].hand->feasible();
    }
    EXPECT_GT(infeasible, 0);
    EXPECT_EQ(got.stats.hand_checked, got.grasps.size());
    EXPECT_EQ(hand.calls->load(), got.grasps.size());
}

TEST(HandCheck, AHandThatAcceptsNothingLeavesNoGraspAndCountsWhy) {
    const SurfacePoints pts = test::torus_points(300, 11, 0.1, 0.04);
    PlanParams p = base(2);
    p.output_grasps = 10;
    p.hand_check = [](const std::array<Eigen::Vector3d, 4>&,
                      const std::array<Eigen::Vector3d, 4>&) {
        HandPlacement h;
        h.cause = HandPlacement::kCollision;
        return h;
    };
    const PlanResult got = plan_grasps(pts, p);
    EXPECT_TRUE(got.grasps.empty());
    EXPECT_GT(got.stats.hand_checked, 0u);
    EXPECT_EQ(got.stats.hand[HandPlacement::kCollision], got.stats.hand_checked);
    EXPECT_EQ(got.stats.hand[HandPlacement::kFeasible], 0u);
}

}  // namespace
}  // namespace fcgrasp
