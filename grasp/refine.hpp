#pragma once
/// Refinement past concurrency: the best grasps' contacts moved to neighbouring surface points
/// while the exact test holds and ε grows. The paper's search only finds grasps with a concurrent
/// equilibrium; the moved grasps need not have one, and often have a larger ε.
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/types.hpp"

namespace fcgrasp {

/// The `grasp:` keys of refinement.
struct RefineParams {
    bool enabled = true;  ///< `refine`; `--no-refine` turns it off
    int seeds = 100;      ///< `refine_seeds`: how many of the best grasps are refined, >= 1
    int neighbors = 8;    ///< `refine_neighbors`: candidate points per contact, 1..64
    int rounds = 4;       ///< `refine_rounds`: at most this many moves per grasp, >= 1
    /// `refine_random_tests_per_point`, 0..10^6: random 4-sets given the exact test for more
    /// seeds, per input point (125: 100,000 on 800 points, ~0.5 s), so that small inputs stay
    /// fast. The best `refine_seeds` of the force-closure ones (by exact ε) are refined beside
    /// the search's best and join the ranked grasps (origin "random"): the search's concurrent
    /// grasps crowd where the normals meet, random 4-sets start refinement elsewhere
    /// (BENCHMARKS.md, "ε100 on the analytic shapes"). 0 = none; the paper's method only.
    double random_tests_per_point = 125.0;
    void validate() const;  ///< throws InputError("grasp.refine_...", ...)
};

struct RefineStats {
    std::uint64_t seeds = 0;  ///< grasps refinement started from
    /// Random 4-sets tested for seeds (refine_random_tests_per_point × points).
    std::uint64_t random_tests = 0;
    std::uint64_t random_seeds = 0;  ///< seeds among them (force closure, kept by the filters)
    std::uint64_t moves_tested = 0;  ///< moved grasps given the exact test and ε
    std::uint64_t improved = 0;      ///< seeds whose ε refinement raised
    std::uint64_t added = 0;         ///< refined grasps new to the ranked list
    double refine_s = 0.0;
};

/// One refined grasp: its contacts (ascending) and exact ε.
struct RefinedGrasp {
    ContactIndices indices;
    double epsilon = 0.0;
    std::size_t seed = 0;  ///< which seed it came from
};

/// The k nearest other points of every point (a uniform grid; ties by index), k <= 64.
std::vector<std::vector<std::uint32_t>> nearest_neighbors(const SurfacePoints& points, int k);

/// Best-improvement hill climbing from each seed: each round tries moving each contact to each
/// of its `neighbors` nearest points, keeps the move with the largest exact ε if it beats the
/// current one and passes the exact test and `allowed` (the hand filters), and stops after
/// `rounds` moves or when no move improves. Seeds are refined in parallel, each on its own, so
/// the result does not depend on the thread count. Returns one grasp per improved seed, in
/// seed order. `stop` (Ctrl-C, the time budget) is polled between moves; a stopped seed keeps
/// the moves it made.
std::vector<RefinedGrasp> refine_grasps(const SurfacePoints& points, const WrenchFrame& frame,
                                        const std::vector<ContactIndices>& seeds,
                                        const std::vector<double>& seed_epsilon,
                                        const RefineParams& params, double half_angle_deg,
                                        int cone_edges, int threads,
                                        const std::function<bool(const ContactIndices&)>& allowed,
                                        const std::function<bool()>& stop, RefineStats* stats);

}  // namespace fcgrasp
