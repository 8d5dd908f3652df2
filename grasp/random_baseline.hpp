#pragma once
/// The competitor a user would otherwise write: uniformly random 4-subsets of the points, each
/// decided by the exact force-closure test.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "grasp/types.hpp"

namespace fcgrasp {

struct RandomBaselineParams {
    double half_angle_deg = 10.0;  ///< θ, (0, 90) degrees
    std::uint64_t seed = 1;        ///< seeds each block of 1024 tests (with the block's number)
    int threads = 0;               ///< 0 = all cores
    double time_budget_s = 0.0;    ///< stop after this many seconds (0 = none)
    std::uint64_t max_tests =
        0;  ///< stop after this many 4-sets (0 = none); one of the two is needed
    std::uint64_t max_grasps =
        0;                ///< stop after this many distinct grasps in block order (0 = all)
    int cone_edges = 16;  ///< edges of the inscribed cones of the exact test
    const std::atomic<bool>* cancel = nullptr;
    void validate() const;  ///< throws InputError naming the parameter
};

struct RandomBaselineResult {
    std::vector<ContactIndices> grasps;  ///< distinct force-closure 4-sets, ascending indices
    std::uint64_t tests = 0;             ///< 4-sets drawn and decided
    std::uint64_t prefiltered = 0;       ///< of those, rejected by the half-space necessary test
    std::string stopped_early;           ///< "", "max_grasps", "time_budget" or "interrupted"
    double first_grasp_s = -1.0;
    double search_s = 0.0;
};

/// Draws 4 distinct indices uniformly per test in blocks of 1024; block b uses a stream seeded by
/// (seed, b), blocks are merged in order and repeats dropped, so a max_tests run gives the same
/// result for any number of threads. A cheap exact necessary condition rejects most sets before
/// the LP: if all four friction cones lie in one open half-space (tested for the half-spaces around
/// each normal and around their mean), the forces cannot positively span R^3.
RandomBaselineResult random_baseline(const SurfacePoints& points,
                                     const RandomBaselineParams& params);

}  // namespace fcgrasp
