// fc_grasp_search's memory guard (max_grasps_in_memory, "grasp_limit") and progress callback.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/search.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// `n` points uniform by area on the torus R = 0.1, r = 0.05 about the z axis, inward normals.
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

SearchParams params_with(int depth, int threads) {
    SearchParams p;
    p.depth = depth;
    p.threads = threads;
    return p;
}

/// `got` is the first got.size() grasps of `full`: same indices, bitwise the same certificates.
void expect_prefix_of(const std::vector<FoundGrasp>& full, const std::vector<FoundGrasp>& got,
                      const std::string& label) {
    ASSERT_LE(got.size(), full.size()) << label;
    for (std::size_t i = 0; i < got.size(); ++i) {
        ASSERT_EQ(got[i].indices, full[i].indices) << label << ", grasp " << i;
        ASSERT_TRUE(got[i].certificate.point == full[i].certificate.point)
            << label << ", grasp " << i;
    }
}

class SearchLimits : public ::testing::Test {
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

SurfacePoints* SearchLimits::points_ = nullptr;
SearchResult* SearchLimits::full_ = nullptr;

TEST_F(SearchLimits, DefaultLimitDoesNotBindOnSmallRuns) {
    EXPECT_EQ(SearchParams{}.max_grasps_in_memory, kDefaultMaxGraspsInMemory);
    EXPECT_EQ(full_->stats.stopped_early, "");
    EXPECT_LT(full_->grasps.size(), kDefaultMaxGraspsInMemory);
}

TEST_F(SearchLimits, GraspLimitKeepsTheFirstGraspsOfTheFullRunForAnyThreads) {
    ASSERT_GT(full_->grasps.size(), 5000u);
    for (const std::uint64_t n : {1u, 50u, 5000u}) {
        for (const int threads : {1, 2, 8}) {
            SearchParams p = params_with(3, threads);
            p.max_grasps_in_memory = n;
            const SearchResult r = fc_grasp_search(*points_, p);
            const std::string label =
                "limit " + std::to_string(n) + ", threads " + std::to_string(threads);
            EXPECT_EQ(r.stats.stopped_early, "grasp_limit") << label;
            EXPECT_EQ(r.stats.num_grasps, n) << label;
            expect_prefix_of(full_->grasps, r.grasps, label);
            EXPECT_LT(r.stats.cells_completed, r.stats.top_level_cells) << label;
        }
    }
}

TEST_F(SearchLimits, TheSmallerOfMaxGraspsAndTheLimitNamesTheStop) {
    SearchParams p = params_with(3, 2);
    p.max_grasps = 40;
    p.max_grasps_in_memory = 50;
    SearchResult r = fc_grasp_search(*points_, p);
    EXPECT_EQ(r.stats.stopped_early, "max_grasps");
    EXPECT_EQ(r.stats.num_grasps, 40u);
    p.max_grasps = 60;
    r = fc_grasp_search(*points_, p);
    EXPECT_EQ(r.stats.stopped_early, "grasp_limit");
    EXPECT_EQ(r.stats.num_grasps, 50u);
    expect_prefix_of(full_->grasps, r.grasps, "max_grasps 60, limit 50");
}

TEST_F(SearchLimits, ALimitAboveTheTotalChangesNothing) {
    SearchParams p = params_with(3, 2);
    p.max_grasps_in_memory = full_->grasps.size() + 1;
    const SearchResult r = fc_grasp_search(*points_, p);
    EXPECT_EQ(r.stats.stopped_early, "");
    ASSERT_EQ(r.grasps.size(), full_->grasps.size());
    expect_prefix_of(full_->grasps, r.grasps, "limit above the total");
}

TEST(SearchLimitsParams, ZeroLimitIsRejectedNamingTheParameter) {
    SearchParams p;
    p.max_grasps_in_memory = 0;
    try {
        p.validate();
        ADD_FAILURE() << "max_grasps_in_memory = 0 accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "max_grasps_in_memory");
        EXPECT_EQ(e.message(), "= 0 must be >= 1");
    }
    p.max_grasps_in_memory = 1;
    EXPECT_NO_THROW(p.validate());
}

TEST(SearchLimitsParams, TooManyPointsNamesTheLimitAndTheFix) {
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
        EXPECT_EQ(e.message(),
                  "the search accepts at most 65535 points (16-bit indices), got 65536; "
                  "downsample the cloud first (voxel_downsample or sample)");
    }
}

struct Recorder {
    std::vector<SearchProgress> calls;
    std::atomic<int> inside{0};
    bool overlapped = false;
    std::function<void(const SearchProgress&)> callback() {
        return [this](const SearchProgress& p) {
            if (inside.fetch_add(1) != 0) overlapped = true;
            calls.push_back(p);
            inside.fetch_sub(1);
        };
    }
};

void expect_monotone(const std::vector<SearchProgress>& calls) {
    for (std::size_t i = 1; i < calls.size(); ++i) {
        EXPECT_GE(calls[i].cells_done, calls[i - 1].cells_done) << "call " << i;
        EXPECT_GE(calls[i].grasps, calls[i - 1].grasps) << "call " << i;
        EXPECT_GE(calls[i].elapsed_s, calls[i - 1].elapsed_s) << "call " << i;
        EXPECT_EQ(calls[i].cells_total, calls[0].cells_total) << "call " << i;
    }
}

TEST(SearchProgressCallback, IsThrottledMonotoneAndEndsAtTheTotals) {
    // Long enough (seconds) for several throttled calls before the final one.
    const SurfacePoints points = torus(800, 3);
    for (const int threads : {1, 2, 8}) {
        Recorder rec;
        SearchParams p = params_with(4, threads);
        p.progress = rec.callback();
        const SearchResult r = fc_grasp_search(points, p);
        const std::string label = "threads " + std::to_string(threads);
        ASSERT_FALSE(rec.calls.empty()) << label;
        EXPECT_FALSE(rec.overlapped) << label;
        expect_monotone(rec.calls);
        const SearchProgress& last = rec.calls.back();
        EXPECT_GT(last.cells_total, 0u) << label;
        EXPECT_LE(last.cells_total, r.stats.top_level_cells) << label;
        EXPECT_EQ(last.cells_done, last.cells_total) << label;
        EXPECT_EQ(last.grasps, r.stats.num_grasps) << label;
        EXPECT_EQ(last.elapsed_s, r.stats.search_s) << label;
        // One call per 0.5 s claimed after the first 0.5 s, plus the final one.
        EXPECT_LE(rec.calls.size(), static_cast<std::size_t>(r.stats.search_s / 0.5) + 1) << label;
        if (r.stats.search_s > 1.5) {
            EXPECT_GE(rec.calls.size(), 2u) << label;
        }
    }
}

TEST_F(SearchLimits, ProgressOfAStoppedRunEndsAtTheFinishedPrefix) {
    Recorder rec;
    SearchParams p = params_with(3, 2);
    p.max_grasps = 50;
    p.progress = rec.callback();
    const SearchResult r = fc_grasp_search(*points_, p);
    ASSERT_FALSE(rec.calls.empty());
    expect_monotone(rec.calls);
    EXPECT_EQ(rec.calls.back().grasps, 50u);
    EXPECT_LT(rec.calls.back().cells_done, rec.calls.back().cells_total);
    EXPECT_EQ(r.stats.stopped_early, "max_grasps");
}

TEST_F(SearchLimits, AProgressCallbackChangesNothing) {
    SearchParams p = params_with(3, 2);
    Recorder rec;
    p.progress = rec.callback();
    const SearchResult with = fc_grasp_search(*points_, p);
    ASSERT_EQ(with.grasps.size(), full_->grasps.size());
    expect_prefix_of(full_->grasps, with.grasps, "with a progress callback");
}

}  // namespace
}  // namespace fcgrasp
