#pragma once
/// The planner's parts (internal to grasp/): when to stop, the hand's filters, the diversity
/// index and the exact ranking, shared by the collecting and the streaming plan.
#include <tbb/task_arena.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"
#include "grasp/quality.hpp"

namespace fcgrasp::detail {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

inline std::array<Eigen::Vector3d, 4> gather(const std::vector<Eigen::Vector3d>& v,
                                             const ContactIndices& q) {
    return {v[q[0]], v[q[1]], v[q[2]], v[q[3]]};
}

inline bool cancelled(const PlanParams& params) {
    return params.search.cancel != nullptr && params.search.cancel->load();
}

/// When the run must stop: Ctrl-C, or the end of grasp.time_budget_s, which bounds the whole run
/// (search or sampling get kSearchShare of it, or kStreamingSearchShare when streaming; ranking and
/// refinement the rest).
struct StopRule {
    const PlanParams& params;
    Clock::time_point deadline;
    bool timed = false;
    bool operator()() const { return cancelled(params) || (timed && Clock::now() >= deadline); }
    const char* reason() const { return cancelled(params) ? "interrupted" : "time_budget"; }
};
inline constexpr double kSearchShare = 0.75;
/// The streaming search's share: its candidates' exact ranking is left for the end.
inline constexpr double kStreamingSearchShare = 0.5;

/// Ranked order: score (ε × inferred_weight^num_inferred) descending, ties by indices.
inline bool better(const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.score() != b.score()) return a.score() > b.score();
    return a.indices < b.indices;
}

/// The selected grasps of a diversity rule (similar_grasps with `pairs` contacts within d),
/// indexed by the grid cells (side d) of their contacts. A grasp similar to a selected one has
/// `pairs` of its contacts within d of contacts of that grasp, so one of its first 5 - pairs
/// contacts is: the 27 cells around each of those hold every grasp it must be compared with.
class DiversityIndex {
  public:
    explicit DiversityIndex(double d, int pairs = 3) : d_(d), pairs_(pairs) {}
    bool similar_to_selected(const std::array<Eigen::Vector3d, 4>& x) const;
    void add(const std::array<Eigen::Vector3d, 4>& x);
    std::size_t size() const { return taken_.size(); }

  private:
    std::array<std::int64_t, 3> cell(const Eigen::Vector3d& p) const;
    struct CellHash {
        std::size_t operator()(const std::array<std::int64_t, 3>& c) const;
    };
    double d_;
    int pairs_;
    std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>, CellHash> grid_;
    std::vector<std::array<Eigen::Vector3d, 4>> taken_;
};

/// The hand's hard filters (issue 4), for the search's grasps and for refined ones alike.
class HandFilter {
  public:
    enum Verdict {
        kKept,
        kFacingSensor,
        kDoubtfulOrientation,
        kTooFewObserved,
        kOnEdge,
        kSeparation,
        kSpan,
        kUnreachable
    };
    HandFilter(const SurfacePoints& points, const HandParams& hand,
               const std::vector<std::uint8_t>& reachable,
               const std::vector<std::uint8_t>& point_flags);
    /// The first filter the grasp fails, in the order the stats count them.
    Verdict operator()(const ContactIndices& q) const;
    std::optional<std::array<bool, 4>> reachability(const ContactIndices& q) const;
    /// hand.inferred_weight^(inferred contacts of q): PlannedGrasp::weight.
    double weight(const ContactIndices& q) const;
    /// Whether a kept grasp may have point i as a contact: false if a filter of the point alone
    /// (facing the sensor, doubtful orientation, edge, unreachable when required) removes every
    /// grasp with it. And whether it was observed (not kPointInferred).
    bool point_usable(std::uint32_t i) const;
    bool point_observed(std::uint32_t i) const;
    /// The PlanStats counter of a filter.
    static std::uint64_t PlanStats::*counter(Verdict v);

  private:
    const SurfacePoints& points_;
    const HandParams& hand_;
    const std::vector<std::uint8_t>& reachable_;
    const std::vector<std::uint8_t>& flags_;
    double sep2_, span2_;
};

/// The exact ranking. Every candidate sits in a max-heap keyed by an upper bound of its ε, at one
/// of four levels of cost and tightness: the circular cones' support in directions of the grasp
/// (~1 µs), the same after 10 descent steps (~3 µs), the exact ε of circumscribed 4-edge cones
/// (~20 µs), the exact test and exact ε (~50 µs). The top entry is refined to its next level and
/// pushed back; when the top entry is an exact ε, no other candidate can beat it (their ε <= their
/// bound <= it), so it is final: grasps leave the heap in exact ε order. A final grasp similar to a
/// selected one is skipped (diversity), and a candidate similar to a selected one is dropped before
/// it costs anything more, since the selected grasp is better. The top entries are refined in
/// batches of a fixed size, in parallel; the batch size does not depend on the thread count, so
/// neither do the results.
///
/// Candidates come all at once (the constructor's vector, given the first bound by the first
/// fill) or one by one with their first bound (add, the streaming plan), which may then prune the
/// heap by a threshold (tighten) that the streaming pool's final check makes safe.
class Ranker {
  public:
    Ranker(const SurfacePoints& points, const WrenchFrame& frame, const PlanParams& params,
           const StopRule& stop, std::vector<PlannedGrasp>& candidates, PlanStats& stats);

    /// Appends to `selected` the next grasps in exact ε order that pass diversity against it,
    /// until it holds `want` or no candidate is left; false if interrupted. May be called again
    /// with more grasps in `selected` (refined ones): diversity then holds against those too.
    bool fill(std::vector<PlannedGrasp>& selected, std::size_t want);

    /// Adds a candidate whose first bound (epsilon_upper_bound × its weight: a bound of its score)
    /// is `bound`, or with `descended` its bound after the second level's descent steps
    /// (kDescentSteps).
    void add(PlannedGrasp candidate, double bound, bool descended = false);
    static constexpr int kDescentSteps = 10;
    std::size_t size() const { return heap_.size(); }

    /// The ε of the `want`-th grasp of the greedy diverse selection of the candidates so far (0
    /// when there are fewer, or the run was stopped), found without removing anything: candidates
    /// similar to a selected grasp are set aside at their level, since the grasp they resemble
    /// may itself be displaced by a better one that comes later. Candidates whose bound is below
    /// it are removed and listed in `removed` (their index before compaction and their bound);
    /// the candidates are compacted and `renumbered[old]` is each kept one's new index, or
    /// 0xFFFFFFFF. A later grasp can lower this value (it may be similar to several selected
    /// ones), so removal is only safe with a check at the end (StreamingPool::unsettled_items).
    /// `selected` receives the selection's candidates (new indices), best first. When more than
    /// `cap` candidates are left, those below the median bound are removed too: the returned
    /// threshold is then above the selection's value, which `phi` receives. With `probe` > 0 the
    /// selection is only estimated, cheaply: the exact ε of the `probe` best bounds not yet
    /// exact, then the greedy diverse selection of the grasps whose exact ε is known. Its value
    /// is usually below the true one, and when it is not, removal is undone at the end.
    double tighten(std::size_t want, std::size_t cap, std::size_t probe,
                   std::vector<std::uint32_t>& renumbered,
                   std::vector<std::pair<std::uint32_t, double>>& removed,
                   std::vector<std::uint32_t>& selected, double& phi);
    /// After the deadline: completes `selected` (kept, best first) with the cheap selection of
    /// tighten(probe): candidates by bound, those not similar to a chosen grasp given their exact
    /// ε past the deadline (milliseconds: batches of 4 per missing grasp). Not the exact top N:
    /// stats.ranking_exact is false.
    void fill_known(std::vector<PlannedGrasp>& selected, std::size_t want);
    /// While true, the parallel work runs in the caller's task arena, isolated: called from inside
    /// the streaming search, whose idle workers then help.
    void set_in_search(bool in_search) { in_search_ = in_search; }
    /// Adds a candidate whose exact ε is known and which passed the exact test (a refined one).
    void add_exact(PlannedGrasp candidate);

  private:
    enum Level : std::uint8_t {
        kSupport = 0,
        kDescent = 1,
        kCircumscribed = 2,
        kExact = 3,
        kHand = 4,  // the exact ε and the hand's placement (PlanParams::hand_check)
        kDropped = 5
    };
    struct Entry {
        double value;  // an upper bound of ε, or ε itself at kExact
        Level level;
        std::uint32_t candidate;
    };
    // Heap order: larger value on top; at equal value an unfinished entry first (its ε may equal
    // the value), then smaller indices, so the final order is by ε, ties by indices.
    struct Order {
        const std::vector<PlannedGrasp>* candidates;
        Level final;
        bool operator()(const Entry& a, const Entry& b) const;
    };
    Order order() const { return Order{&candidates_, final_}; }

    bool start(std::size_t want);
    /// The cheap selection of tighten(probe) and fill_known; `taken` grasps are already chosen.
    /// With `hand` false (tighten's estimate) a hand's check is not asked: grasps whose exact ε
    /// is known count unless the hand already refused them. The estimate can then be above the
    /// feasible selection's value; the final exact check visits again what that removed.
    /// fill_known writes its selection, so it asks the hand.
    double estimate_selection(std::size_t want, std::size_t probe,
                              std::vector<std::uint32_t>& selected,
                              const std::vector<PlannedGrasp>* taken = nullptr, bool hand = false);
    /// The pruning and compaction of tighten().
    double prune(double phi, std::size_t cap, std::vector<std::uint32_t>& renumbered,
                 std::vector<std::pair<std::uint32_t, double>>& removed,
                 std::vector<std::uint32_t>& selected, double& phi_out);
    bool evaluate(std::vector<Entry>& entries);
    /// Pops the top entries, refining them a level, until the top is exact; false if stopped.
    bool refine_top(std::vector<Entry>& batch);
    bool interrupted();

    const SurfacePoints& points_;
    const WrenchFrame& frame_;
    const PlanParams& params_;
    const StopRule& stop_;
    std::vector<PlannedGrasp>& candidates_;
    PlanStats& stats_;
    tbb::task_arena arena_;
    DiversityIndex diversity_;
    ForceClosureParams fc_;
    QualityParams qp_;
    std::vector<Entry> heap_;
    /// The level at which a candidate is final: kExact, or kHand with a hand that must be
    /// feasible (a grasp the hand cannot make is dropped there, so every selection, and so every
    /// threshold the streaming pool prunes by, is over feasible grasps only).
    Level final_ = kExact;
    bool started_ = false;
    bool parking_ = false;
    bool in_search_ = false;
    bool finishing_ = false;  // fill_known(): past the deadline, only Ctrl-C stops        //
                              // tighten(): similar candidates are set aside, not dropped
    std::vector<Entry> parked_;
};

}  // namespace fcgrasp::detail
