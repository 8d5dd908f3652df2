// The streaming search and plan: every grasp of the canonical search reaches the sink, the
// streamed exact top N equals the collected one (also when memory pruning forces revisits), and
// the distinct counter's estimate holds its error bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/grasp_keys.hpp"
#include "grasp/numeric.hpp"
#include "grasp/planner.hpp"
#include "grasp/search.hpp"
#include "grasp/streaming_search.hpp"
#include "tests/common/shapes.hpp"

namespace fcgrasp {
namespace {

using Vec3 = Eigen::Vector3d;

using test::ellipsoid;
using test::torus_points;

/// Counts every 4-set it receives, and the items they came from.
class CountingSink : public GraspSink {
  public:
    void start(int) override {}
    void found(int, const FoundGrasp* grasps, std::size_t count, std::uint32_t item,
               std::uint64_t) override {
        std::lock_guard<std::mutex> lock(mutex_);
        for (std::size_t i = 0; i < count; ++i) {
            ++times[grasps[i].indices];
            items.insert(item);
            ++raw;
        }
    }
    std::uint64_t distinct() const override { return times.size(); }
    std::map<ContactIndices, int> times;
    std::set<std::uint32_t> items;
    std::uint64_t raw = 0;

  private:
    std::mutex mutex_;
};

TEST(StreamingSearch, DeliversEveryGraspOfTheCanonicalSearchAsOftenAsItFindsIt) {
    for (const SurfacePoints& pts : {torus_points(300, 2), ellipsoid(5, 250)}) {
        for (int threads : {1, 2}) {
            SearchParams sp;
            sp.depth = 3;
            sp.threads = threads;
            const SearchResult canonical = fc_grasp_search(pts, sp);
            ASSERT_GT(canonical.grasps.size(), 1000u);
            StreamingSearch stream(pts, sp);
            CountingSink sink;
            const SearchStats st = stream.run(sink);
            EXPECT_EQ(st.stopped_early, "");
            EXPECT_EQ(st.work_items_done, st.work_items);
            EXPECT_EQ(st.raw_found, canonical.stats.raw_found);
            EXPECT_EQ(sink.raw, canonical.stats.raw_found);
            EXPECT_EQ(st.cells_searched, canonical.stats.cells_searched);
            ASSERT_EQ(sink.times.size(), canonical.grasps.size());
            for (const FoundGrasp& g : canonical.grasps) ASSERT_EQ(sink.times.count(g.indices), 1u);

            // Visiting every item again finds the same 4-sets, the same number of times.
            CountingSink again;
            const std::vector<std::uint32_t> all(sink.items.begin(), sink.items.end());
            stream.revisit(all, again, 0.0);
            EXPECT_EQ(again.raw, sink.raw);
            EXPECT_EQ(again.times, sink.times);
        }
    }
}

TEST(StreamingSearch, VisitsTheBestScoredCellsFirst) {
    // A cell crossed by axes from every side scores near 1; one whose axes all come from one
    // side scores <= 0.
    SurfacePoints pts;
    for (const Vec3& n : {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0),
                          Vec3(0, 0, 1), Vec3(0, 0, -1)}) {
        pts.positions.push_back(-n);  // on the unit sphere, normal pointing to the centre
        pts.normals.push_back(n);
    }
    const std::vector<std::uint32_t> all = {0, 1, 2, 3, 4, 5}, one_side = {0, 2, 4};
    EXPECT_GT(cell_score(pts, all, Vec3::Zero(), 1.0), 0.5);
    EXPECT_LE(cell_score(pts, one_side, Vec3::Zero(), 1.0), 0.0);
    // Longer arms (the same directions, contacts twice as far) score higher.
    SurfacePoints far = pts;
    for (Vec3& x : far.positions) x *= 2.0;
    EXPECT_GT(cell_score(far, all, Vec3::Zero(), 1.0), cell_score(pts, all, Vec3::Zero(), 1.0));
}

PlanParams base(bool diversity, std::size_t output, int threads) {
    PlanParams p;
    p.search.depth = 3;
    p.search.threads = threads;
    p.hand.diversity = diversity;
    p.refine.enabled = false;
    p.output_grasps = output;
    p.stream = PlanParams::Stream::kAlways;
    return p;
}

void expect_same(const PlanResult& a, const PlanResult& b, const std::string& what) {
    ASSERT_EQ(a.grasps.size(), b.grasps.size()) << what;
    for (std::size_t i = 0; i < a.grasps.size(); ++i) {
        EXPECT_EQ(a.grasps[i].indices, b.grasps[i].indices) << what << " grasp " << i;
        EXPECT_EQ(a.grasps[i].epsilon, b.grasps[i].epsilon) << what << " grasp " << i;
    }
    // A run that skipped cells by the proven bound finds fewer grasps (tests/grasp/test_set_bound).
    const auto skipped = [](const PlanResult& r) {
        return r.stats.search.cells_bounded + r.stats.search.samples_bounded;
    };
    if (skipped(a) == 0 && skipped(b) == 0) {
        EXPECT_EQ(a.stats.num_grasps, b.stats.num_grasps) << what;
    }
}

TEST(StreamingPlan, TopNEqualsTheCollectedRanking) {
    const SurfacePoints torus = torus_points(400, 4);
    const SurfacePoints ell = ellipsoid(9, 300);
    for (const SurfacePoints* pts : {&torus, &ell})
        for (bool diversity : {false, true})
            for (std::size_t output : {std::size_t{10}, std::size_t{100}}) {
                PlanParams collect = base(diversity, output, 2);
                collect.stream = PlanParams::Stream::kNever;
                const PlanResult expected = plan_grasps(*pts, collect);
                // All of them, or as many diverse ones as there are.
                ASSERT_GE(expected.grasps.size(), diversity ? output / 2 : output);
                for (int threads : {1, 2}) {
                    const std::string what = "diversity " + std::to_string(diversity) +
                                             ", output " + std::to_string(output) + ", threads " +
                                             std::to_string(threads);
                    const PlanResult streamed = plan_grasps(*pts, base(diversity, output, threads));
                    EXPECT_TRUE(streamed.stats.ranking_exact) << what;
                    EXPECT_EQ(streamed.stats.search.work_items_done,
                              streamed.stats.search.work_items);
                    expect_same(streamed, expected, what);
                }
            }
}

TEST(StreamingPlan, MemoryPruningIsUndoneByRevisitsAndStaysExact) {
    // 1000 candidates at most: the lower half is removed over and over, including grasps that
    // end up in the top 100, so the items they came from must be visited again.
    const SurfacePoints pts = torus_points(400, 4);
    PlanParams collect = base(true, 100, 2);
    collect.stream = PlanParams::Stream::kNever;
    const PlanResult expected = plan_grasps(pts, collect);
    for (int threads : {1, 2}) {
        PlanParams p = base(true, 100, threads);
        p.max_candidates = 1000;
        const PlanResult streamed = plan_grasps(pts, p);
        EXPECT_GT(streamed.stats.ranking_revisits, 0u);
        EXPECT_GT(streamed.stats.ranking_revisited_items, 0u);
        EXPECT_TRUE(streamed.stats.ranking_exact);
        expect_same(streamed, expected, "threads " + std::to_string(threads));
        // The pool stayed near its cap (it may pass it by one flush before the next pruning).
        EXPECT_LT(streamed.stats.pool_peak, 100'000u);
    }
}

TEST(StreamingPlan, RefinedOutputIsTheSameOnEveryThreadCount) {
    const SurfacePoints pts = ellipsoid(9, 300);
    PlanParams p = base(true, 50, 1);
    p.refine.enabled = true;
    const PlanResult one = plan_grasps(pts, p);
    p.search.threads = 2;
    const PlanResult two = plan_grasps(pts, p);
    expect_same(one, two, "refined");
    ASSERT_EQ(one.grasps.size(), 50u);
    for (std::size_t i = 0; i < one.grasps.size(); ++i) {
        if (i > 0) {
            EXPECT_GE(one.grasps[i - 1].epsilon, one.grasps[i].epsilon);
        }
        // Certificates are chosen by the sample's key, not by which worker came first.
        ASSERT_EQ(one.grasps[i].certificate.has_value(), two.grasps[i].certificate.has_value());
        if (one.grasps[i].certificate) {
            EXPECT_EQ(one.grasps[i].certificate->point, two.grasps[i].certificate->point);
        }
    }
}

TEST(StreamingPlan, ATimeBudgetStillWritesTheRequestedGrasps) {
    // 1500 points at D = 4: the complete search takes far longer than 1.5 s.
    const SurfacePoints pts = torus_points(1500, 6);
    PlanParams p = base(true, 100, 0);
    p.search.depth = 4;
    p.search.time_budget_s = 1.5;
    const PlanResult r = plan_grasps(pts, p);
    EXPECT_EQ(r.stats.stopped_early, "time_budget");
    EXPECT_LT(r.stats.search.work_items_done, r.stats.search.work_items);
    EXPECT_EQ(r.grasps.size(), 100u);
    for (std::size_t i = 1; i < r.grasps.size(); ++i)
        EXPECT_GE(r.grasps[i - 1].epsilon, r.grasps[i].epsilon);
}

TEST(StreamingPlan, AutoStreamsWithABudgetOrManyPoints) {
    EXPECT_EQ(auto_time_budget_s(2000), 0.0);
    EXPECT_EQ(auto_time_budget_s(2001), 20.0);
    const SurfacePoints pts = torus_points(300, 3);
    PlanParams p = base(true, 10, 0);
    p.stream = PlanParams::Stream::kAuto;
    EXPECT_TRUE(plan_grasps(pts, p).stats.streamed);  // the proven bound's skips need the stream
    p.prune = false;
    EXPECT_FALSE(plan_grasps(pts, p).stats.streamed);  // small, unbounded, no pruning: collected
    p.search.time_budget_s = 30.0;
    const PlanResult bounded = plan_grasps(pts, p);
    EXPECT_TRUE(bounded.stats.streamed);
    EXPECT_EQ(bounded.stats.time_budget_s, 30.0);
    p.stream = PlanParams::Stream::kNever;
    EXPECT_FALSE(plan_grasps(pts, p).stats.streamed);
    EXPECT_EQ(parse_stream("true"), PlanParams::Stream::kAlways);
    EXPECT_THROW(parse_stream("yes please"), InputError);
}

TEST(DistinctCounter, EstimatesWithinItsErrorBoundAndIgnoresRepeats) {
    for (std::uint64_t n : {1000ull, 100'000ull, 1'000'000ull}) {
        DistinctCounter c, a, b;
        for (std::uint64_t k = 1; k <= n; ++k) {
            c.add(k * 0x9E3779B97F4A7C15ull);
            c.add(k * 0x9E3779B97F4A7C15ull);  // a repeat changes nothing
            (k % 3 ? a : b).add(k * 0x9E3779B97F4A7C15ull);
        }
        const double e = c.estimate();
        EXPECT_NEAR(e, static_cast<double>(n), 4.0 * DistinctCounter::kRelativeError * n) << n;
        a.merge(b);
        EXPECT_EQ(a.estimate(), e) << "merged counters give the estimate of one counter";
    }
}

TEST(KeyIndex, MapsKeysAndSaysWhatIsPresent) {
    KeyIndex index;
    for (std::uint32_t i = 1; i <= 10000; ++i) EXPECT_EQ(index.insert(i * 7919ull, i), i);
    EXPECT_EQ(index.size(), 10000u);
    EXPECT_EQ(index.insert(7919ull, 99), 1u);  // present: the old value
    EXPECT_EQ(index.find(7919ull * 5000), 5000u);
    EXPECT_EQ(index.find(3), KeyIndex::kAbsent);
    EXPECT_FALSE(index.add(7919ull));
    EXPECT_TRUE(index.add(5));
}

}  // namespace
}  // namespace fcgrasp
