#pragma once
/// Search → certificate check → exact verification → Ferrari–Canny ranking: the grasp stage.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/hand_check.hpp"
#include "grasp/random_baseline.hpp"
#include "grasp/refine.hpp"
#include "grasp/search.hpp"

namespace fcgrasp {

enum class SearchMethod { kPaper, kRandom };
const char* to_string(SearchMethod method);              ///< "paper" or "random"
SearchMethod parse_search_method(const std::string& s);  ///< throws InputError("method", ...)

/// What a real hand needs of a grasp (issue 4), applied to the certified grasps before ranking
/// (separation, span, reachability) and to the ranked list (diversity). Distances in metres.
struct HandParams {
    double min_contact_separation = 0.0;  ///< finger width: no two contacts closer, 0 = off
    double max_span = 0.0;                ///< hand size: no two contacts farther apart, 0 = off
    /// Drop grasps with a contact a finger cannot approach. Needs per-point reachability, which
    /// the caller computes (ray casts, geometry/reachability.hpp) and passes to plan_grasps.
    bool require_reachable = false;
    /// Length of the approach ray of a finger, 0 = half the diagonal of the points' bounding box.
    double finger_length = 0.0;
    /// The output holds no two grasps that differ in at most one contact's neighbourhood (three of
    /// their contacts pair up within diversity_distance), so the top of the list offers real
    /// choices: the greedy selection in exact ε order.
    bool diversity = true;
    double diversity_distance = 0.0;  ///< 0 = 5% of the diagonal of the points' bounding box
    /// Drop grasps with a contact whose orientation_confidence (the per-point field of
    /// orient_normals, 0..1) is below this: its normal's sign, and so the grasp, is in doubt.
    /// In [0, 1]; 0 = off. Points without the field are never dropped. The caller marks the
    /// points (plan_grasps' point flags).
    double min_orientation_confidence = kDefaultMinOrientationConfidence;
    static constexpr double kDefaultMinOrientationConfidence = 0.5;
    /// Drop grasps with fewer observed contacts than this (0..4): a grasp resting only on
    /// inferred surface (kPointInferred) rests on a guess. Points are observed unless marked.
    int min_observed_contacts = 1;
    /// The ranking's one total order is ε × inferred_weight^num_inferred (PlannedGrasp::score):
    /// an inferred contact rests on completed surface, a guess that may be off by millimetres, so
    /// a grasp on seen surface is preferred unless an inferred one is clearly better. In (0, 1];
    /// 1 = ε alone. 0.8 makes a grasp with two inferred contacts need 1.56× the ε of an observed
    /// one to rank above it.
    double inferred_weight = kDefaultInferredWeight;
    /// Drop grasps with a contact whose surface variation (the per-point field of
    /// estimate_normals, kSurfaceVariationField) is above this: at an edge or a corner the
    /// estimated normal is a blur of the faces' normals, which no face of the object has, and a
    /// finger there rests on the edge. `fcgrasp run` raises it to kNoiseFloorFactor times the
    /// points' median (sensor noise raises every point's variation; an edge stands out above
    /// it). In [0, 1/3]; 0 = off. The caller marks the points (kPointOnEdge).
    double max_surface_variation = kDefaultMaxSurfaceVariation;
    static constexpr double kDefaultMaxSurfaceVariation = 0.04;
    static constexpr double kNoiseFloorFactor = 4.0;
    static constexpr double kDefaultInferredWeight = 0.8;
    void validate() const;  ///< throws InputError naming the key
};

/// The edge limit a run uses: `max_surface_variation` (HandParams), raised to kNoiseFloorFactor
/// times the median of the points' surface variations (at most 1/3); 0 stays 0 (off).
double edge_limit(double max_surface_variation, std::vector<float> variation);

struct PlanParams {
    SearchMethod method = SearchMethod::kPaper;
    /// The work bound of a run (issue 26): at most this many members of a sample point are
    /// enumerated (SearchParams::max_sample_members; 0 = all, the paper's search). Where many axes
    /// meet, a point has hundreds of members and millions of nearly equal grasps; 24 of them keep
    /// 97% of the unbounded run's ε100 on the duck and the paper's torus (94% of a 120 s run's on a
    /// concave waist) at a third to a fortieth of the time (BENCHMARKS.md, "Bounded work"). The
    /// same on every machine and thread count, unlike a time budget.
    static constexpr int kDefaultMaxSampleMembers = 24;
    static SearchParams default_search() {
        SearchParams s;
        s.max_sample_members = kDefaultMaxSampleMembers;
        return s;
    }
    SearchParams search = default_search();  ///< θ, seed, threads, time budget, max_grasps: both
    std::uint64_t max_tests = 0;  ///< random method: 4-sets to test (0 = until the time budget)
    /// How many of the best grasps (by ε) to return, 0 = all. Only they need the exact test and ε.
    std::uint64_t output_grasps = 1000;
    /// Edges of the inscribed linearized friction cones of both the exact test and ε, 16..64.
    int cone_edges = 16;
    /// Whether the paper's search streams its grasps into the ranking as it finds them, best
    /// cells first (StreamingSearch): memory is bounded by the candidates that can still reach
    /// the output, not by the grasps found, and a time budget is spent on the best cells. The
    /// collecting search (every grasp first, in the canonical order) is faster on complete runs
    /// of small point sets (the 1200-point torus: 23 s against 45 s), so kAuto streams when the run
    /// has a time budget or more than kStreamAbovePoints points. The output is the same either
    /// way for a search that runs to its end. Never for output_grasps = 0, max_grasps or the
    /// random method.
    enum class Stream { kAuto, kAlways, kNever };
    Stream stream = Stream::kAuto;
    static constexpr std::size_t kStreamAbovePoints = 1500;
    /// Streaming: candidates held at most while the search runs (about 250 bytes each), >= 1000.
    /// Past it the lower half by bound is removed; the items they came from are visited again at
    /// the end if one of them could still be written, so the output stays exact.
    std::size_t max_candidates = std::size_t{1} << 20;
    /// Streaming: skip the cells and sample points of the search whose grasps provably cannot be
    /// written (SetBound below the pool's threshold; grasp/set_bound.hpp). The output is the same
    /// as without (the skipped items are visited again if the threshold falls below their bound);
    /// false visits and enumerates everything, for comparisons.
    bool prune = true;
    /// Resolve a zero search.time_budget_s from the point count (auto_time_budget_s); the
    /// default of `fcgrasp run` (grasp.time_budget_s: auto).
    bool auto_time_budget = false;
    HandParams hand;  ///< filters a hand needs
    /// A real hand (issue 27; hand/ builds it from a URDF), or empty. The ranking asks it lazily,
    /// for the grasps at the top of its exact order only (those it writes and the ones above
    /// them it drops), so millions of found grasps never reach it.
    HandCheck hand_check;
    /// With hand_check: true (and auto, empty) writes feasible grasps only, the exact top N
    /// among feasible grasps (diversity among feasible ones only); false writes the top N by ε as
    /// without a hand, each with its placement (feasible or not) for information. True without a
    /// hand is the caller's error to report (the runner: grasp.require_hand_feasible).
    std::optional<bool> require_hand_feasible;
    bool hand_required() const { return hand_check && require_hand_feasible.value_or(true); }
    /// At most this many grasps are given to hand_check (0 = no limit). A hand that can make
    /// none of an object's grasps (too small, too large) would otherwise be asked of every
    /// candidate, at milliseconds each; past the limit the rest are dropped unchecked
    /// (stats.hand_limit_reached, stopped_early "hand_limit", ranking_exact false).
    std::uint64_t max_hand_checks = 20000;
    /// The document's `hand` entry, set with hand_check.
    std::shared_ptr<const HandInfo> hand_info;
    RefineParams refine;    ///< refinement of the best grasps past concurrency
    void validate() const;  ///< throws InputError naming the parameter
};

/// Per-point marks for plan_grasps, as bits; the caller computes them from the cloud.
enum PointFlag : std::uint8_t {
    /// Observed by a sensor whose position is known, with an inward normal facing it: a surface a
    /// sensor saw faces it, so this normal points out of the object.
    kPointFacingSensor = 1u << 0,
    /// Its orientation_confidence is below hand.min_orientation_confidence.
    kPointDoubtfulOrientation = 1u << 1,
    /// Inferred, not observed (its `observed` field is 0: e.g. completed by complete_symmetry).
    kPointInferred = 1u << 2,
    /// Its surface_variation is above hand.max_surface_variation: an edge or a corner.
    kPointOnEdge = 1u << 3,
};

/// Where a written grasp comes from.
enum class GraspOrigin { kSearch, kRandom, kRefined };
const char* to_string(GraspOrigin origin);                  ///< "search", "random" or "refined"
const char* to_string(PlanParams::Stream stream);           ///< "auto", "true" or "false"
PlanParams::Stream parse_stream(const std::string& value);  ///< throws InputError("stream", ...)

struct PlannedGrasp {
    ContactIndices indices;                  ///< ascending
    std::optional<Certificate> certificate;  ///< the paper's search only
    double epsilon = 0.0;                    ///< Ferrari–Canny ε (L1, scaled torques)
    /// hand.inferred_weight^num_inferred: the ranking's key is score() = ε × weight.
    double weight = 1.0;
    double score() const { return epsilon * weight; }
    /// Per finger, whether it can approach its contact (when reachability was given).
    std::optional<std::array<bool, 4>> reachable;
    GraspOrigin origin = GraspOrigin::kSearch;
    /// The hand's configuration (PlanParams::hand_check), for the grasps it was asked of: the
    /// written ones and those the ranking reached above them.
    std::shared_ptr<const HandPlacement> hand;
};

/// What plan_grasps says of each grasp it returns (kept apart from PlannedGrasp, which the
/// ranking holds for every grasp found).
struct GraspDescription {
    /// The exact test's equilibrium: contact forces with Σ |f_i| = 1.
    std::array<Eigen::Vector3d, 4> forces{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                          Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    /// A point the four lines of force meet at (a concurrent equilibrium for the inscribed
    /// cones, see grasp/concurrency.hpp), or none: refined and random grasps may have only pencil
    /// or regulus equilibria.
    std::optional<Eigen::Vector3d> concurrency;
};

struct PlanStats {
    SearchStats search;                     ///< the paper's search (num_points, cells, stop, ...)
    std::uint64_t num_grasps = 0;           ///< distinct grasps found and certified
    std::uint64_t failed_certificate = 0;   ///< found but whose certificate did not re-check
    std::uint64_t verified = 0;             ///< grasps given the exact test
    std::uint64_t failed_verification = 0;  ///< of those, failed it (dropped, never hidden)
    /// Grasps each hand filter removed (a grasp is counted by the first filter it fails, in this
    /// order), and the certified grasps left for ranking.
    std::uint64_t removed_min_contact_separation = 0, removed_max_span = 0, removed_unreachable = 0;
    /// Grasps with an observed contact whose inward normal faces the sensor that saw it: a
    /// surface the sensor saw faces it, so such a normal points out of the object (always on).
    std::uint64_t removed_facing_sensor = 0;
    /// Grasps with a contact whose orientation confidence is below
    /// hand.min_orientation_confidence (counted after facing_sensor).
    std::uint64_t removed_doubtful_orientation = 0;
    /// Grasps with fewer observed contacts than hand.min_observed_contacts (counted after those).
    std::uint64_t removed_too_few_observed = 0;
    /// Grasps with a contact on an edge (kPointOnEdge, hand.max_surface_variation; counted after
    /// those).
    std::uint64_t removed_on_edge = 0;
    std::uint64_t removed_diversity = 0;  ///< ranked grasps skipped as too close to a better one
    std::uint64_t zero_epsilon = 0;       ///< passed the exact test with ε = 0 (dropped)
    /// Work of the exact ranking: candidates given the bound after descent steps, the
    /// circumscribed-cone bound, and the exact ε (every candidate gets the first bound).
    std::uint64_t ranking_descent = 0, ranking_circumscribed = 0, ranking_exact_epsilon = 0;
    std::uint64_t num_output_candidates = 0;
    /// Streaming: candidates removed because their bound fell below a proven threshold (one of
    /// them never written, see Ranker::tighten), the times that threshold was raised, and the
    /// most candidates held at once.
    std::uint64_t ranking_pruned = 0, ranking_tightenings = 0, pool_peak = 0;
    /// Streaming: rounds of visiting work items again to make the ranking exact, and the items
    /// visited again in all (see StreamingPool::unsettled_items).
    std::uint64_t ranking_revisits = 0, ranking_revisited_items = 0;
    /// Streaming past kExactDistinctLimit (4,194,304) distinct grasps: num_grasps and the search's
    /// count are a HyperLogLog estimate (relative standard error 0.81%), and the filters' counts
    /// may count a grasp once per time it was found.
    bool num_grasps_estimated = false;
    /// Streaming with a time budget: grasps found but not yet bounded when the search's share
    /// of the budget ended, left out (as if not visited).
    std::uint64_t dropped_at_deadline = 0;
    double diversity_distance = 0.0, finger_length = 0.0;  ///< the values used (auto resolved)
    RefineStats refine;              ///< refinement's work and time (not in num_grasps)
    std::uint64_t random_tests = 0;  ///< random method: 4-sets tested
    double random_tests_per_s = 0.0;
    /// "", "max_grasps", "grasp_limit", "time_budget", "interrupted", "hand_limit"
    std::string stopped_early;
    /// True if the output is the exact top N by ε (the greedy diverse top N with diversity) of
    /// the grasps found; false only when the ranking was interrupted.
    bool ranking_exact = true;
    /// True if the output is the exact top N over every grasp the paper's (canonical) search
    /// finds, not only over those this run found: the search ran to its end, no sample point
    /// was capped (SearchParams::max_sample_members), and the ranking was exact. Cells skipped by
    /// the proven bound (SetBound) do not matter: what they hold could not be written.
    bool top_n_proven = false;
    double first_grasp_s = -1.0, search_s = 0.0, verify_s = 0.0, rank_s = 0.0, total_s = 0.0;
    double time_budget_s = 0.0;  ///< the budget used (auto resolved), 0 = none
    bool streamed = false;       ///< the streaming search ran (PlanParams::stream)
    /// The hand (PlanParams::hand_check): grasps given to it, and of those, the ones it refused
    /// by cause, indexed by HandPlacement::Cause (reach, joint limits, collision, pre-grasp);
    /// hand[0] counts the feasible ones. hand_s is the checks' summed time (all threads).
    std::uint64_t hand_checked = 0;
    std::array<std::uint64_t, HandPlacement::kCauses> hand{};
    double hand_s = 0.0;
    bool hand_limit_reached = false;  ///< PlanParams::max_hand_checks stopped the checks
};

struct PlanResult {
    std::vector<PlannedGrasp>
        grasps;  ///< by ε descending, ties by indices; all pass the exact test
    std::vector<GraspDescription> descriptions;  ///< one per grasp, in the same order
    PlanStats stats;
    WrenchFrame frame;  ///< torque reference used for the exact test and ε
};

/// Runs the chosen search and returns the best `output_grasps` grasps by exact ε, each confirmed by
/// the exact force-closure test. The ranking is exact and proves it: candidates are refined best
/// first through upper bounds of ε of increasing cost (the circular cones' support function in
/// directions of the grasp; the exact ε of circumscribed cones) to the exact ε, and a grasp is
/// final once its exact ε is at least every other candidate's bound. With diversity, the output
/// is the greedy selection in exact ε order of grasps not similar_grasps() to a better selected
/// one, and holds `output_grasps` whenever that many such grasps exist. Grasps with ε = 0 are
/// never returned. Results do not depend on the thread count.
///
/// Streaming (PlanParams::stream): the search's grasps are bounded as they are found, best cells
/// first, and only candidates that may still be written are kept (StreamingPool, in
/// grasp/streaming.hpp); a final check visits again the work items whose removed grasps could
/// matter, so a run that is not stopped returns the same grasps as the collecting one. With a
/// time budget the output is the exact top N of the grasps visited, or, when the budget ends
/// during the ranking, completed from the exact ε known (stats.ranking_exact false).
///
/// `reachable`, when not empty, holds for each point whether a finger can approach it (see
/// geometry/reachability.hpp); it is reported per finger and, with hand.require_reachable,
/// filters. Throws InputError("grasp.require_reachable", ...) if that is set without it.
/// `point_flags`, when not empty, marks each point with PointFlag bits: grasps with a contact
/// kPointFacingSensor are removed first (stats.removed_facing_sensor), then those with a contact
/// kPointDoubtfulOrientation (stats.removed_doubtful_orientation).
PlanResult plan_grasps(const SurfacePoints& points, const PlanParams& params,
                       const std::vector<std::uint8_t>& reachable = {},
                       const std::vector<std::uint8_t>& point_flags = {});

/// grasp.time_budget_s: auto, in seconds: no limit (0) up to 2000 points, whose complete search and
/// exact ranking take seconds to tens of seconds, 20 s above (the streaming search then visits the
/// best cells first; BENCHMARKS.md, "Streaming").
double auto_time_budget_s(std::size_t points);

/// The diagonal of the points' axis-aligned bounding box (metres), 0 for no points: the scale the
/// hand filters' automatic distances are relative to.
double points_diagonal(const SurfacePoints& points);

/// Whether grasps a and b differ in at most one contact's neighbourhood: three contacts of a pair
/// up one-to-one with three of b within `distance`. The diversity filter's test. With `pairs`
/// (1..4), whether that many contacts pair up one-to-one within `distance`.
bool similar_grasps(const std::array<Eigen::Vector3d, 4>& a,
                    const std::array<Eigen::Vector3d, 4>& b, double distance, int pairs = 3);

}  // namespace fcgrasp
