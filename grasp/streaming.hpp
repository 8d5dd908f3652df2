#pragma once
/// The streaming plan's receiver (internal to grasp/): the search's grasps are deduplicated,
/// certified, filtered and bounded as they are found, and only those whose bound can still reach
/// the output stay, in the exact ranking's heap.
#include <atomic>
#include <cstdint>
#include <limits>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "grasp/grasp_keys.hpp"
#include "grasp/ranking.hpp"
#include "grasp/streaming_search.hpp"

namespace fcgrasp::detail {

/// Distinct grasps counted exactly up to this many (a KeyIndex of at most 2^23 slots, 96 MB);
/// beyond it the count is the HyperLogLog estimate (PlanStats::num_grasps_estimated).
inline constexpr std::size_t kExactDistinctLimit = std::size_t{1} << 22;

class StreamingPool final : public GraspSink {
  public:
    /// `want`: the output size the threshold is proven for. `cos_theta`: the certificate's cone.
    /// `candidates` is the ranker's candidate vector.
    StreamingPool(const SurfacePoints& points, const PlanParams& params, const WrenchFrame& frame,
                  const HandFilter& filter, Ranker& ranker, std::vector<PlannedGrasp>& candidates,
                  PlanStats& stats, double cos_theta, std::size_t want);

    /// The end of the search's share of the time budget: arrivals not bounded by then are left
    /// out (PlanStats::dropped_at_deadline).
    void set_deadline(Clock::time_point deadline) { deadline_ = deadline, timed_ = true; }
    void start(int workers) override;
    void found(int worker, const FoundGrasp* grasps, std::size_t count, std::uint32_t item,
               std::uint64_t order) override;
    std::uint64_t distinct() const override { return fresh_.load(std::memory_order_relaxed); }
    /// The proven threshold of the moment (Ranker::tighten; φ while visiting again): the search
    /// skips what cannot reach it, and its skips are noted as removed grasps are.
    double threshold() const override { return tau_.load(std::memory_order_relaxed); }
    void pruned(int worker, std::uint32_t item, double bound) override;

    /// After a pass of the search: hands on what the workers still buffer.
    void end_pass();
    /// The check that makes the streamed ranking exact. The output is the greedy diverse top N
    /// of the candidates kept, and it is that of every grasp visited if no grasp removed on the
    /// way (its bound below the threshold of the moment) has a bound of at least φ, the ε of the
    /// N-th grasp of that selection: a grasp below φ can neither be written nor change what is
    /// (it can only hide grasps worse than itself). Returns φ and the work items (ranks) that
    /// removed a grasp with a bound >= φ; after they are visited again with begin_revisit(φ)
    /// (their grasps then kept down to φ) the check is repeated, until no item is left.
    double unsettled_items(std::vector<std::uint32_t>& items);
    /// The next pass visits items again: their grasps are repeats (not counted again), kept
    /// when their bound is >= phi.
    void begin_revisit(double phi, const std::vector<std::uint32_t>& items);
    static constexpr std::uint32_t kNoItem = 0xFFFFFFFFu;  ///< refined grasps
    /// The cheap estimate of the selection (Ranker::tighten with a probe), for selection().
    void estimate_selection() {
        tighten_locked(std::numeric_limits<std::size_t>::max(), 4 * want_);
    }
    /// The greedy diverse selection of the last check or estimate, best first.
    std::vector<PlannedGrasp> selection() const;
    /// Adds a refined grasp (exact ε known) unless the candidates already hold it; true if added.
    bool add_refined(PlannedGrasp grasp);
    /// At the end: the counts in stats (num_grasps, exactly or estimated, and the candidates).
    void finish();

  private:
    struct Arrival {
        FoundGrasp grasp;
        std::uint64_t order;
        std::uint32_t item;
    };
    struct Candidate {
        PlannedGrasp grasp;
        double bound;
        std::uint64_t order;
        std::uint32_t item;
        bool descended = false;  // bound is the second level's
    };
    struct Buffer {
        std::vector<Arrival> raw, fresh;
        std::vector<Candidate> kept;
        DistinctCounter counter;
        PlanStats removed;  // filter and certificate counts not yet added to stats
        std::vector<std::pair<std::uint32_t, double>> pruned;  // (item, bound), not yet noted
    };
    /// Dedups, bounds and admits the worker's buffered arrivals; without `force` it defers (and
    /// returns) when another worker holds the lock and the buffer has room.
    void flush(Buffer& b, bool force);
    bool lock_or_defer(std::unique_lock<std::mutex>& lock, const Buffer& b, bool force);
    void admit_locked(Buffer& b);
    /// Ranker::tighten, then the indexes renumbered; returns the selection's value φ.
    double tighten_locked(std::size_t cap, std::size_t probe);
    /// A grasp of `item` removed with this bound: the item's record of its largest.
    void note_removed(std::uint32_t item, double bound);

    const SurfacePoints& points_;
    const PlanParams& params_;
    const WrenchFrame& frame_;
    const HandFilter& filter_;
    Ranker& ranker_;
    std::vector<PlannedGrasp>& candidates_;
    PlanStats& stats_;
    QualityParams qp_;
    double cos_theta_;
    std::size_t want_;

    std::vector<Buffer> buffers_;
    std::mutex mutex_;
    KeyIndex seen_;      // every distinct key so far, while exact_
    bool exact_ = true;  // seen_ still holds every distinct key
    KeyIndex pooled_;    // key -> candidate index in the ranker
    // Grasps between the two locks of a flush (first seen, not yet pooled or dropped): the
    // smallest order key of their arrivals, and the certificate that came with it.
    std::unordered_map<std::uint64_t, Arrival> pending_;
    std::vector<std::uint64_t> orders_;  // per pooled candidate, its certificate's order key
    std::vector<std::uint32_t> items_;   // per pooled candidate, its work item
    std::atomic<double> tau_{0.0};       // the ranker's proven threshold
    std::atomic<std::uint64_t> fresh_{0};
    std::vector<std::uint32_t> selected_;  // the last tightening's selection
    std::vector<double> removed_max_;      // per work item, the largest bound of a removed grasp
    bool revisit_ = false;
    bool timed_ = false;
    Clock::time_point deadline_;
    bool past_deadline() const { return timed_ && !revisit_ && Clock::now() >= deadline_; }
    std::size_t next_tighten_;
};

}  // namespace fcgrasp::detail
