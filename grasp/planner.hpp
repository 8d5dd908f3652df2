#pragma once
/// Search → certificate check → exact verification → Ferrari–Canny ranking: the grasp stage.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/random_baseline.hpp"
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
    /// The output holds no two grasps whose four contacts all lie within diversity_distance of
    /// the other grasp's contacts, so the top of the list offers real choices.
    bool diversity = true;
    double diversity_distance = 0.0;  ///< 0 = 5% of the diagonal of the points' bounding box
    void validate() const;            ///< throws InputError naming the key
};

struct PlanParams {
    SearchMethod method = SearchMethod::kPaper;
    SearchParams search;  ///< θ, seed, threads, time budget, max_grasps apply to both methods
    std::uint64_t max_tests = 0;  ///< random method: 4-sets to test (0 = until the time budget)
    /// How many of the best grasps (by ε) to return, 0 = all. Only they need the exact test and ε.
    std::uint64_t output_grasps = 1000;
    int verify_cone_edges = 16;  ///< inscribed cone edges of the exact test, >= 3
    int quality_cone_edges = 8;  ///< inscribed cone edges of ε, >= 3
    HandParams hand;             ///< filters a hand needs
    void validate() const;       ///< throws InputError naming the parameter
};

struct PlannedGrasp {
    ContactIndices indices;                  ///< ascending
    std::optional<Certificate> certificate;  ///< the paper's search only
    double epsilon = 0.0;                    ///< Ferrari–Canny ε (L1, scaled torques)
    /// Per finger, whether it can approach its contact (when reachability was given).
    std::optional<std::array<bool, 4>> reachable;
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
    std::uint64_t removed_diversity = 0;  ///< ranked grasps skipped as too close to a better one
    std::uint64_t num_output_candidates = 0;
    double diversity_distance = 0.0, finger_length = 0.0;  ///< the values used (auto resolved)
    std::uint64_t random_tests = 0;                        ///< random method: 4-sets tested
    double random_tests_per_s = 0.0;
    std::string stopped_early;  ///< "", "max_grasps", "grasp_limit", "time_budget", "interrupted"
    /// True if the output is the exact top N by ε; false if the candidate cap of plan_grasps cut
    /// the bound-ordered visit short (then it is the top N of the best 2N by the bound).
    bool ranking_exact = true;
    double first_grasp_s = -1.0, search_s = 0.0, verify_s = 0.0, rank_s = 0.0, total_s = 0.0;
};

struct PlanResult {
    std::vector<PlannedGrasp>
        grasps;  ///< by ε descending, ties by indices; all pass the exact test
    PlanStats stats;
    WrenchFrame frame;  ///< torque reference used for the exact test and ε
};

/// Runs the chosen search and returns the best `output_grasps` grasps by exact ε, each confirmed by
/// the exact force-closure test. Ranking is exact: grasps are visited in decreasing order of the
/// cheap upper bound epsilon_upper_bound (>= ε) and the visit stops once the bound falls below the
/// ε of the N-th best grasp found so far, so the returned set is the true top N by ε among the
/// grasps that pass the exact test. The exact ε costs milliseconds (a 6D hull) while the bound
/// costs microseconds, so the visit is capped at max(2N, N + 100) grasps (max(4N, N + 300) with
/// diversity, which skips near-duplicates): beyond the cap the output is the top N by exact ε of
/// the best-bound candidates, and stats.ranking_exact says so. With diversity the output is the
/// greedy selection in ε order of grasps not similar to a better selected one, and the visit
/// stops once the bound falls below the ε of the N-th selected grasp.
///
/// `reachable`, when not empty, holds for each point whether a finger can approach it (see
/// geometry/reachability.hpp); it is reported per finger and, with hand.require_reachable,
/// filters. Throws InputError("grasp.require_reachable", ...) if that is set without it.
/// `facing_sensor`, when not empty, marks (1) each observed point whose inward normal faces its
/// sensor; grasps on such a point are removed first (stats.removed_facing_sensor).
PlanResult plan_grasps(const SurfacePoints& points, const PlanParams& params,
                       const std::vector<std::uint8_t>& reachable = {},
                       const std::vector<std::uint8_t>& facing_sensor = {});

/// The diagonal of the points' axis-aligned bounding box (metres), 0 for no points: the scale the
/// hand filters' automatic distances are relative to.
double points_diagonal(const SurfacePoints& points);

/// Whether grasps a and b have all four contacts within `distance` of the other's (each contact
/// of a has one of b within `distance`, and each of b one of a): the diversity filter's test.
bool similar_grasps(const std::array<Eigen::Vector3d, 4>& a,
                    const std::array<Eigen::Vector3d, 4>& b, double distance);

}  // namespace fcgrasp
