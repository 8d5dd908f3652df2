#include "grasp/search.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "grasp/error.hpp"
#include "grasp/grasp_keys.hpp"
#include "grasp/numeric.hpp"
#include "grasp/search_internal.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
using namespace search_detail;
namespace {

std::string describe(double x) {
    std::ostringstream s;
    s << x;
    return s.str();
}

std::string describe(const Eigen::Vector3d& v) {
    std::ostringstream s;
    s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
    return s.str();
}

/// Normals whose length is off 1 by at most this are renormalised; longer or shorter ones are
/// refused, since they are more likely a bug upstream than rounding.
constexpr double kNormalLengthTolerance = 1e-3;
/// Normals within this of unit length are unit up to rounding and used as given, so that results
/// on unit normals do not move by an ulp.
constexpr double kUnitUpToRounding = 1e-12;

/// Checks every position and normal (InputError naming the point); returns a copy of the points
/// with the normals that are not unit up to rounding renormalised, or nothing if none needs it.
std::optional<SurfacePoints> checked_points(const SurfacePoints& points) {
    bool renormalise = false;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const std::string point = "point " + std::to_string(i);
        const Eigen::Vector3d& x = points.positions[i];
        if (!x.allFinite())
            throw InputError("positions", point + " is at " + describe(x) +
                                              ", which is not finite; positions must be finite");
        const Eigen::Vector3d& n = points.normals[i];
        if (!n.allFinite())
            throw InputError("normals", point + " has normal " + describe(n) +
                                            ", which is not finite; normals must be finite "
                                            "inward unit vectors");
        const double length = n.norm();
        if (length == 0.0)
            throw InputError("normals", point + " has the zero normal " + describe(n) +
                                            "; normals must be inward unit vectors");
        if (!(std::abs(length - 1.0) <= kNormalLengthTolerance)) {
            std::ostringstream message;
            message.precision(10);
            message << point << " has normal " << describe(n) << " of length " << length
                    << "; normals must be inward unit vectors (length 1 within "
                    << kNormalLengthTolerance << "): normalise them first";
            throw InputError("normals", message.str());
        }
        renormalise = renormalise || std::abs(length - 1.0) > kUnitUpToRounding;
    }
    if (!renormalise) return std::nullopt;
    SurfacePoints unit = points;
    for (Eigen::Vector3d& n : unit.normals) {
        const double length = n.norm();
        if (std::abs(length - 1.0) > kUnitUpToRounding) n /= length;
    }
    return unit;
}

}  // namespace

void SearchParams::validate() const {
    if (!(half_angle_deg > 0.0 && half_angle_deg < 90.0))
        throw InputError("half_angle_deg", "= " + describe(half_angle_deg) + " must be in (0, 90)");
    if (depth < 1 || depth > 8)
        throw InputError("depth", "= " + std::to_string(depth) + " must be in 1..8");
    if (subdivision < 2 || subdivision > 64)
        throw InputError("subdivision", "= " + std::to_string(subdivision) + " must be in 2..64");
    if (certificate_cone_edges < 3)
        throw InputError("certificate_cone_edges",
                         "= " + std::to_string(certificate_cone_edges) + " must be >= 3");
    if (max_sample_members != 0 && max_sample_members < 4)
        throw InputError("max_sample_members",
                         "= " + std::to_string(max_sample_members) + " must be 0 (all) or >= 4");
    if (samples_per_cell < 1)
        throw InputError("samples_per_cell",
                         "= " + std::to_string(samples_per_cell) + " must be >= 1");
    if (!(cube_scale >= 1.0 && cube_scale <= 1000.0))
        throw InputError("cube_scale", "= " + describe(cube_scale) + " must be in [1, 1000]");
    if (threads < 0)
        throw InputError("threads", "= " + std::to_string(threads) + " must be >= 0 (0 = all)");
    if (!(time_budget_s >= 0.0) || !std::isfinite(time_budget_s))
        throw InputError("time_budget_s",
                         "= " + describe(time_budget_s) + " must be >= 0 (0 = no limit)");
    if (max_grasps_in_memory < 1) throw InputError("max_grasps_in_memory", "= 0 must be >= 1");
}

Cube initial_cube(const SurfacePoints& points, double cube_scale) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (const auto& p : points.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double side = cube_scale * (hi - lo).maxCoeff();
    return Cube{0.5 * (lo + hi) - Eigen::Vector3d::Constant(0.5 * side), side};
}

namespace search_detail {
std::optional<SurfacePoints> checked_input(const SurfacePoints& input, const SearchParams& params) {
    params.validate();
    if (input.size() < 4)
        throw InputError("points",
                         "the search needs at least 4 points, got " + std::to_string(input.size()));
    if (input.size() > 65535)
        throw InputError("points",
                         "the search accepts at most 65535 points (16-bit indices), got " +
                             std::to_string(input.size()) +
                             "; downsample the cloud first (voxel_downsample or sample)");
    if (input.normals.size() != input.size())
        throw InputError("normals", "there are " + std::to_string(input.normals.size()) +
                                        " normals for " + std::to_string(input.size()) + " points");
    return checked_points(input);
}
}  // namespace search_detail

namespace {

/// One top-level cell's grasps: its own samples, then each sub-cell's subtree, in order.
struct TopResult {
    std::vector<GraspList> parts;
    bool done = false, complete = false;
};

/// The canonical order (see fc_grasp_search): finished top-level cells are merged in index order,
/// each grasp kept the first time it comes, until the goal (max_grasps, or the memory guard).
class OrderedMerge {
  public:
    OrderedMerge(Context& ctx, std::size_t cells) : ctx_(ctx), results_(cells) {
        const SearchParams& p = ctx.params;
        const std::uint64_t wanted = p.max_grasps > 0 ? p.max_grasps : UINT64_MAX;
        goal_ = std::min(wanted, p.max_grasps_in_memory);
        goal_reason_ = goal_ < wanted ? kGraspLimit : kMaxGrasps;
    }
    TopResult& result(std::size_t t) { return results_[t]; }
    /// Cell t is finished (complete or not): merges every finished cell at the frontier.
    void finish(std::size_t t) {
        std::lock_guard<std::mutex> lock(mutex_);
        results_[t].done = true;
        merge_locked();
    }
    /// Cells [0, frontier()) are merged; at the end, the finished prefix.
    std::size_t frontier() const { return frontier_; }
    bool reached_goal() const { return merged_.size() >= goal_; }
    int goal_reason() const { return goal_reason_; }
    std::vector<FoundGrasp> take() { return std::move(merged_); }

  private:
    void merge_locked() {
        while (!blocked_ && frontier_ < results_.size() && results_[frontier_].done) {
            TopResult& r = results_[frontier_];
            if (!r.complete) {
                blocked_ = true;  // a stopped cell ends the prefix
                break;
            }
            for (GraspList& part : r.parts) {
                for (const FoundGrasp& g : part) {
                    if (merged_.size() >= goal_) break;
                    if (keys_.add(key_of(g.indices))) merged_.push_back(g);
                }
                ctx_.raw_released.fetch_add(part.size(), std::memory_order_relaxed);
                GraspList().swap(part);
            }
            ++frontier_;
            ctx_.merged.store(merged_.size(), std::memory_order_relaxed);
            if (merged_.size() >= goal_) {
                ctx_.request_stop(goal_reason_);
                blocked_ = true;
            }
        }
    }

    Context& ctx_;
    std::vector<TopResult> results_;
    std::mutex mutex_;
    std::size_t frontier_ = 0;
    std::vector<FoundGrasp> merged_;
    KeyIndex keys_;
    bool blocked_ = false;
    std::uint64_t goal_ = 0;
    int goal_reason_ = kMaxGrasps;
};

/// SearchParams::progress at most every 0.5 s, by whichever worker claims the next report time.
class ProgressReport {
  public:
    ProgressReport(const Context& ctx, std::size_t cells) : ctx_(ctx), cells_(cells) {}
    void cell_done() { done_.fetch_add(1); }
    /// A report if one is due (`last`: the final one, at `search_s`).
    void maybe(bool last = false, double search_s = 0.0) {
        if (!ctx_.params.progress) return;
        const auto now_ns = [&] {
            return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - ctx_.start)
                .count();
        };
        if (!last) {
            std::int64_t due = next_ns_.load(std::memory_order_relaxed);
            if (now_ns() < due || !next_ns_.compare_exchange_strong(due, now_ns() + kEveryNs))
                return;
        }
        // Read under the lock so that serialised calls see non-decreasing numbers.
        std::lock_guard<std::mutex> lock(mutex_);
        ctx_.params.progress(SearchProgress{done_.load(), cells_, ctx_.merged.load(),
                                            last ? search_s : now_ns() * 1e-9});
    }

  private:
    static constexpr std::int64_t kEveryNs = 500'000'000;
    const Context& ctx_;
    std::size_t cells_;
    std::atomic<std::uint64_t> done_{0};
    std::atomic<std::int64_t> next_ns_{kEveryNs};
    std::mutex mutex_;
};

/// Lines 5 to 10 for one top-level cell and its subtree, into `r`. `parallel`: the sub-cells are
/// shared out among the arena's workers; else the calling thread does them in turn (the first
/// cells, taken before the arena runs).
void search_top_cell(Context& ctx, const CellPoints& cell, const Cube& initial,
                     std::uint64_t root_path, bool parallel, TopResult& r) {
    const SearchParams& params = ctx.params;
    Workspace ws(ctx);
    r.complete = true;
    if (ctx.should_stop()) {
        r.complete = false;
        return;
    }
    if (cell.points.size() < 4 || !spanning_cell(ctx, ws, cell)) return;
    const Cube cube = initial.cell(cell.index, params.subdivision);
    const std::uint64_t path = child_path(root_path, cell.index);
    r.parts.emplace_back();
    Output own{&r.parts.back()};
    if (!sample_cell(ctx, ws, cell, cube, path, own)) {
        r.complete = false;
        return;
    }
    if (params.depth < 2) return;
    const std::vector<CellPoints> children = partition(ctx, ws, cell.points, cube);
    std::vector<GraspList> lists(children.size());
    std::vector<char> finished(children.size(), 0);
    const auto child_subtree = [&](std::size_t c) {
        Workspace cws(ctx);
        const CellPoints& child = children[c];
        if (ctx.should_stop()) return;
        if (!spanning_cell(ctx, cws, child)) {
            finished[c] = 1;
            return;
        }
        const Cube sub = cube.cell(child.index, params.subdivision);
        const std::uint64_t sub_path = child_path(path, child.index);
        Output out{&lists[c]};
        finished[c] = sample_cell(ctx, cws, child, sub, sub_path, out) &&
                      search_cube(ctx, cws, child.points, sub, 3, sub_path, out);
    };
    if (parallel) {
        // Isolated, so a thread waiting here never picks up another top-level cell.
        tbb::this_task_arena::isolate(
            [&] { tbb::parallel_for(std::size_t{0}, children.size(), child_subtree); });
    } else {
        for (std::size_t c = 0; c < children.size(); ++c) child_subtree(c);
    }
    for (std::size_t c = 0; c < children.size(); ++c) {
        if (!finished[c]) {
            r.complete = false;
            return;
        }
        r.parts.push_back(std::move(lists[c]));
    }
}

constexpr const char* kReasons[] = {"", "max_grasps", "grasp_limit", "time_budget", "interrupted"};

}  // namespace

SearchResult fc_grasp_search(const SurfacePoints& input, const SearchParams& params) {
    const std::optional<SurfacePoints> renormalised = checked_input(input, params);
    const SurfacePoints& points = renormalised ? *renormalised : input;

    SearchResult result;
    SearchStats& stats = result.stats;
    stats.num_points = points.size();
    stats.initial_cube = initial_cube(points, params.cube_scale);
    if (!(stats.initial_cube.side > 0.0))
        throw InputError("points", "all points coincide; the search needs a non-degenerate object");
    const auto m = static_cast<std::uint32_t>(params.subdivision);
    stats.top_level_cells = std::uint64_t{m} * m * m;

    // Line 8 with the certificate's cones, so that M and every certificate agree.
    Context ctx{points, params,
                certificate_cos_half_angle(params.half_angle_deg, params.certificate_cone_edges),
                Clock::now(), std::max(params.max_grasps_in_memory, kMinPending)};
    const std::uint64_t root_path = splitmix64(params.seed);

    // 1. Line 3 at the top level (d = 1), once; the thread that then starts the workers
    // (ParallelStart) helps with it.
    TopLevelWalk walk(ctx, stats.initial_cube);
    std::vector<std::uint32_t> starter_cells, own_cells;  // each thread's buffer of the walk
    ParallelStart workers(params.threads, [&] { walk.walk(starter_cells); });
    walk.walk(own_cells);
    if (!workers.wait_prelude()) workers.wait();  // rethrows
    GroupedHits grouped;
    walk.group(grouped);
    const std::vector<std::uint32_t>& top = grouped.cells;  // the top-level cells with >= 4 hits

    // 2. Each top-level cell and its subtree (search_top_cell), taken in index order, so that
    // early stops waste little, and merged in index order (OrderedMerge).
    OrderedMerge merge(ctx, top.size());
    ProgressReport progress(ctx, top.size());
    std::atomic<std::size_t> next{0};
    const auto take_cell = [&](std::size_t t, bool parallel) {
        TopResult& r = merge.result(t);
        search_top_cell(ctx, grouped.cell(top[t]), stats.initial_cube, root_path, parallel, r);
        const bool complete = r.complete;
        merge.finish(t);
        if (complete) progress.cell_done();
        progress.maybe();
    };
    // Holds back new top-level cells while the finished cells waiting behind the frontier hold
    // half the memory limit in repeats: the frontier's cell (always being worked on) then merges
    // and frees them, so the limit is reached by the kept grasps, deterministically, and not by
    // how far the other workers ran ahead.
    const auto merge_has_room = [&] { return ctx.pending() <= ctx.max_pending / 2; };
    workers.run([&](tbb::task_arena& arena) {
        arena.execute([&] {
            tbb::parallel_for(
                0, arena.max_concurrency(),
                [&](int) {
                    workers.note_running();
                    for (std::size_t t;;) {
                        while (!merge_has_room() && !ctx.should_stop())
                            std::this_thread::sleep_for(std::chrono::milliseconds(1));
                        if ((t = next.fetch_add(1)) >= top.size()) break;
                        take_cell(t, true);
                    }
                },
                tbb::simple_partitioner());
        });
    });
    // 3. Until the arena runs, this thread takes the next top-level cells itself, small ones only
    // (their sub-cells in turn), so that the first grasps do not wait for the threads' start.
    workers.guarded(
        [&] {
            for (std::size_t t = next.load();
                 !workers.running() && t < top.size() &&
                 grouped.hits(top[t]) < ParallelStart::kSmallCell && merge_has_room();
                 t = next.load()) {
                if (next.compare_exchange_strong(t, t + 1)) take_cell(t, false);
            }
        },
        [&] { ctx.request_stop(kInterrupted); });
    workers.wait();

    // 4. What was found, and why the run stopped. Top-level cells without 4 axes are trivially
    // complete; count the finished prefix of all m^3.
    const std::size_t frontier = merge.frontier();
    stats.cells_completed =
        frontier == top.size() ? stats.top_level_cells : std::uint64_t{top[frontier]};
    if (merge.reached_goal())
        stats.stopped_early = kReasons[merge.goal_reason()];
    else if (ctx.stop != kRunning && frontier < top.size())
        stats.stopped_early = kReasons[ctx.stop.load()];
    result.grasps = merge.take();
    stats.num_grasps = result.grasps.size();
    stats.raw_found = ctx.raw_found;
    stats.cells_searched = ctx.cells_searched;
    stats.cells_pruned = ctx.cells_pruned;
    stats.samples_capped = ctx.samples_capped;
    stats.first_grasp_s = ctx.first_grasp_ns >= 0 ? ctx.first_grasp_ns * 1e-9 : -1.0;
    stats.search_s = std::chrono::duration<double>(Clock::now() - ctx.start).count();
    progress.maybe(true, stats.search_s);
    return result;
}

}  // namespace fcgrasp
