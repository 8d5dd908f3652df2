#pragma once
/// Section III's search as a stream: the cells visited best first, every grasp handed to a
/// receiver as it is found and none kept, so that memory and the quality reached in a time budget
/// do not depend on how many grasps the points hold.
#include <cstdint>
#include <memory>
#include <vector>

#include "grasp/search.hpp"

namespace fcgrasp {

struct FoundGrasp;
class SetBound;

/// Receives the grasps of a streaming search (StreamingSearch) as they are found, so that the
/// search holds none of them: memory stays with what the receiver keeps.
class GraspSink {
  public:
    virtual ~GraspSink() = default;
    /// Called once before the first grasp of a pass: `workers` is the number of worker slots.
    virtual void start(int workers) = 0;
    /// The 4-sets found at one sample point p (repeats of earlier ones included), in ascending
    /// order of their indices. Called concurrently; `worker` is in [0, workers) and no two calls
    /// at the same time share it. `item` is the work item they were found in (see
    /// StreamingSearch), `order` a key of the sample, the same on every run and thread count.
    virtual void found(int worker, const FoundGrasp* grasps, std::size_t count, std::uint32_t item,
                       std::uint64_t order) = 0;
    /// Distinct grasps received so far, for progress lines (may be an estimate).
    virtual std::uint64_t distinct() const = 0;
    /// A score no grasp below which can be written as things stand (0: none yet). With a
    /// SetBound (StreamingSearch::set_bound) the search skips the cells and sample points whose
    /// proven bound is below it, and tells the sink through pruned(). Called concurrently.
    virtual double threshold() const { return 0.0; }
    /// Grasps of work item `item` were skipped unfound: none of them scores above `bound`
    /// (< threshold()). As found(), `worker` is the caller's slot.
    virtual void pruned(int /*worker*/, std::uint32_t /*item*/, double /*bound*/) {}
};

/// The streaming search. The work is split into items: a cell's own K samples together with
/// the subtrees of its sub-cells of fewer than kItemPoints axes (searched depth first in the
/// canonical order), while each sub-cell with more becomes an item of its own (as long as the
/// queue has room, kMaxQueuedPoints; else its subtree stays in the item). Items wait in a
/// queue by cell_score and the workers take the best first, so a time budget spends its first
/// seconds where the best grasps are. A run that is not stopped visits every cell of
/// fc_grasp_search with the same random samples, so the sink receives every 4-set the canonical
/// search finds, as often as it finds it. Items are numbered as they are created (the numbers
/// depend on scheduling, what they contain does not) and can be visited again (revisit).
class StreamingSearch {
  public:
    /// Sub-cells with at least this many axes are items of their own.
    static constexpr std::size_t kItemPoints = 24;
    /// Sub-cells become items only while the waiting items hold fewer axes than this in all (4
    /// bytes each); past it a cell's subtree is searched depth first within its item.
    /// The own samples of a cell crossed by at least this many axes are an item apart, visited
    /// after every cell item.
    static constexpr std::size_t kApartPoints = 192;
    static constexpr std::size_t kMaxQueuedPoints = std::size_t{1} << 22;

    /// Checks the input as fc_grasp_search does (InputError); params.max_grasps and
    /// max_grasps_in_memory do not apply (nothing is kept).
    StreamingSearch(const SurfacePoints& points, const SearchParams& params);
    ~StreamingSearch();
    StreamingSearch(const StreamingSearch&) = delete;
    StreamingSearch& operator=(const StreamingSearch&) = delete;

    /// The proven bound by which cells and sample points are skipped when it is below the sink's
    /// threshold (none by default); it must outlive the runs.
    void set_bound(const SetBound* bound);
    /// Visits every cell, best first, until done or stopped (params' time budget from this
    /// call, cancel). SearchStats::num_grasps stays 0: the sink counts.
    SearchStats run(GraspSink& sink);
    /// Visits the given items again (numbers as the sink received them), within `time_budget_s`
    /// seconds (0 = no limit), without creating new items.
    SearchStats revisit(const std::vector<std::uint32_t>& items, GraspSink& sink,
                        double time_budget_s);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// The best-first priority of a cell of the search (higher first). Its margin is how well the
/// axes crossing it can balance a force in any direction: the least over 26 directions u (the
/// faces, edges and corners of a cube) of the largest v_s · u, with v_s the unit vector from point
/// s to the cell's centre oriented into the object; <= 0 means no 4-set of these points is
/// balanced near the centre in some direction, and is returned as it is. A positive margin is
/// multiplied by sqrt(mean distance of the points from the centre / scale): lines of force that
/// meet far from their contacts resist torques with their friction over a long arm. On the torus
/// at 2400 points the margin alone gave an ε100 of 0.032 after 2 s, with the arms 0.080; on the
/// duck at 4000 points 0.0747 and 0.0762 (BENCHMARKS.md, "Streaming").
double cell_score(const SurfacePoints& points, const std::vector<std::uint32_t>& members,
                  const Eigen::Vector3d& centre, double scale);

}  // namespace fcgrasp
