#pragma once
/// Section III: the hierarchical grid search for concurrent 4-fingered force-closure grasps.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "grasp/certificate.hpp"
#include "grasp/enumeration.hpp"
#include "grasp/traversal.hpp"
#include "grasp/types.hpp"

namespace fcgrasp {

/// The default SearchParams::max_grasps_in_memory: about 7.5 GB at kPlanBytesPerGrasp.
inline constexpr std::uint64_t kDefaultMaxGraspsInMemory = 50'000'000;
/// Peak bytes per distinct grasp, upper ends of what was measured (BENCHMARKS.md, "Limits and
/// memory"): the search holds 40 per grasp kept (plus up to 2x while its vector grows), 16 to 32
/// in the dedup set, and 40 per repeat waiting for the merge (94 to 146 measured); plan_grasps
/// adds its 57-byte candidates while the search's result is alive.
inline constexpr std::uint64_t kSearchBytesPerGrasp = 150, kPlanBytesPerGrasp = 150;

/// A snapshot of a running search, for progress lines.
struct SearchProgress {
    std::uint64_t cells_done = 0;   ///< top-level cells finished (of cells_total)
    std::uint64_t cells_total = 0;  ///< top-level cells crossed by >= 4 axes: the units of work
    std::uint64_t grasps = 0;       ///< distinct grasps of the finished prefix, so far
    double elapsed_s = 0.0;         ///< since the search started
};

/// Parameters of fc_grasp_search. Defaults are the paper's (Section IV).
struct SearchParams {
    double half_angle_deg = 10.0;  ///< θ, friction cone half angle, (0, 90) degrees
    int depth = 4;                 ///< D, recursion depth, 1..8
    int subdivision = 10;          ///< m, each cube is split into m×m×m cells, 2..64
    int samples_per_cell = 8;      ///< K, random points p per cell, >= 1
    double cube_scale = 2.0;       ///< initial cube side / longest side of the points' box, 1..1000
    std::uint64_t seed = 1;        ///< seeds every cell's random stream (with the cell's path)
    /// Worker threads, 0 = all cores. While they start (a few tenths of a ms), the calling
    /// thread searches small top-level cells itself, so for that moment there is one more.
    int threads = 0;
    double time_budget_s = 0.0;  ///< stop after this many seconds, 0 = no limit
    std::uint64_t max_grasps =
        0;  ///< stop after the first N grasps of the canonical order, 0 = all
    EnumerationMethod enumeration = EnumerationMethod::kDirect;  ///< find_equilibrium_grasps
    /// At most this many members of a sample point p (the points whose cones contain p) are
    /// enumerated, 0 = all (the paper's search), else >= 4. Where many axes meet (a sphere's
    /// centre, a torus' core circle, a concave waist) a p has hundreds of members and its 4-sets
    /// grow with the fourth power of them: millions of grasps of nearly the same quality, most of
    /// a run's time and memory. The members kept are a random subset, drawn from a hash of the
    /// cell's path, the sample and the point, so the search stays reproducible on every machine
    /// and thread count. The planner's default bounds the work of a run (PlanParams).
    int max_sample_members = 0;
    /// Memory guard, >= 1: at most this many distinct grasps are kept (the first ones of the
    /// canonical order, like max_grasps), and the run also stops if the repeats waiting to be
    /// merged exceed max(it, 2^20). Either way stats.stopped_early = "grasp_limit". The search
    /// holds up to kSearchBytesPerGrasp bytes per grasp, the planner kPlanBytesPerGrasp in all.
    std::uint64_t max_grasps_in_memory = kDefaultMaxGraspsInMemory;
    /// Set from another thread (e.g. a SIGINT handler) to stop; the run then reports "interrupted".
    const std::atomic<bool>* cancel = nullptr;
    /// Called at most every 0.5 s by the worker that finishes a top-level cell, and once at the
    /// end; calls never overlap and their numbers never decrease. Empty: no cost.
    std::function<void(const SearchProgress&)> progress;
    /// E, >= 3: the search certifies only force directions within θ' of their normals, tan θ' =
    /// tan θ · cos(π/E) (certificate_cos_half_angle), the circular cone inside the exact test's
    /// inscribed cones of E or more edges, so that no certified grasp fails that test by
    /// construction. The default suits every exact test with >= 16 edges (the planner's minimum).
    int certificate_cone_edges = kCertificateConeEdges;
    /// What SearchStats::first_grasp_s counts from: the caller's start (the planner passes its
    /// entry, so that the input's checks, the top-level partition and the threads' start count
    /// too). The default, the clock's epoch, means the search's own start.
    std::chrono::steady_clock::time_point timed_from{};
    /// Throws InputError naming the parameter (e.g. "half_angle_deg: = 90 must be in (0, 90)").
    void validate() const;
};

/// One distinct grasp (a 4-set of point indices) with the equilibrium it was first found with.
struct FoundGrasp {
    ContactIndices indices;  ///< ascending
    Certificate certificate;
};

struct SearchStats {
    std::uint64_t num_points = 0;
    std::uint64_t num_grasps = 0;       ///< distinct 4-sets returned
    std::uint64_t raw_found = 0;        ///< 4-sets found counting repeats (across cells and p)
    std::uint64_t cells_searched = 0;   ///< cells with >= 4 axes whose normals positively span
    std::uint64_t cells_pruned = 0;     ///< cells with >= 4 axes whose normals do not
    std::uint64_t cells_completed = 0;  ///< top-level cells in the finished prefix (of m^3)
    /// StreamingSearch with a proven bound: spanning cells and sample points skipped because no
    /// grasp of theirs could be written (SetBound, GraspSink::threshold).
    std::uint64_t cells_bounded = 0, samples_bounded = 0;
    /// Sample points with more members than SearchParams::max_sample_members, of which a subset
    /// was enumerated: when 0 the search found every grasp the paper's search finds.
    std::uint64_t samples_capped = 0;
    /// StreamingSearch: work items created and finished.
    std::uint64_t work_items = 0, work_items_done = 0;
    std::uint64_t top_level_cells = 0;  ///< m^3
    /// Empty, or why the run stopped before the end: "max_grasps", "grasp_limit" (see
    /// SearchParams::max_grasps_in_memory), "time_budget", "interrupted".
    std::string stopped_early;
    /// When any thread first found a grasp (from SearchParams::timed_from); -1 if none.
    double first_grasp_s = -1.0;
    double search_s = 0.0;
    Cube initial_cube;
};

struct SearchResult {
    std::vector<FoundGrasp> grasps;  ///< distinct, in the canonical order (see fc_grasp_search)
    SearchStats stats;
};

/// The initial cube C*: centred on the points' bounding box, side = cube_scale × its longest side.
Cube initial_cube(const SurfacePoints& points, double cube_scale);

/// fc_grasp_search(S, C*, 1) of Section III-A, with cones of half angle θ' (see
/// SearchParams::certificate_cone_edges) in line 8 and so in the certificates. Points need finite
/// positions and inward unit normals: a normal whose length is off 1 by at most 1e-3 is
/// renormalised (on a copy; normals within 1e-12 of unit length are used as given) and the cone
/// tests use the unit normals.
///
/// Canonical order, independent of the number of threads: cells depth first by index (each cell's
/// own K samples before its sub-cells), points p in draw order, and the 4-sets found at one p in
/// lexicographic order of their ascending indices. A grasp is reported once, at its first
/// occurrence in that order, with that occurrence's certificate. Each cell draws its p from a
/// stream seeded by `seed` and the cell's path, so results do not depend on scheduling. With
/// max_grasps the result is exactly the first N grasps of the full run, and so with
/// max_grasps_in_memory when the distinct grasps reach it; with a time budget, cancellation or
/// too many repeats waiting to be merged ("grasp_limit" with fewer than max_grasps_in_memory
/// grasps) it is the full result restricted to the finished prefix of top-level cells
/// (stats.cells_completed), which depends on timing.
///
/// Throws InputError for invalid parameters, fewer than 4 points, more than 65535 points, points
/// whose bounding box has zero size ("points"), a non-finite position ("positions"), or a normal
/// that is missing, zero, not finite or not of unit length within 1e-3 ("normals"); the message
/// names the point by its index and gives the value.
SearchResult fc_grasp_search(const SurfacePoints& points, const SearchParams& params);

}  // namespace fcgrasp
