#pragma once
/// The search's pieces (internal to grasp/), shared by the canonical search (search.cpp) and the
/// streaming one (streaming_search.cpp): Section III's partition, the spanning test of a cell, the
/// K samples of a cell and the depth-first recursion.
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <iterator>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "grasp/grasp_keys.hpp"
#include "grasp/numeric.hpp"
#include "grasp/search.hpp"
#include "grasp/set_bound.hpp"
#include "grasp/spanning.hpp"
#include "grasp/streaming_search.hpp"

namespace fcgrasp::search_detail {

using Clock = std::chrono::steady_clock;

using detail::splitmix64;

/// The path of a child cell: a hash of its parent's path and its index.
inline std::uint64_t child_path(std::uint64_t parent, std::uint32_t index) {
    return splitmix64(parent ^ (0xD1B54A32D192ED03ull * (index + 1)));
}

/// xoshiro256**, seeded from a cell's path: a portable stream, so results match on every machine.
class CellRng {
  public:
    explicit CellRng(std::uint64_t seed) {
        for (auto& s : s_) s = seed = splitmix64(seed);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    std::uint64_t s_[4];
};

/// Grasps of one part of the search in canonical order, repeats included: they are dropped once,
/// when the parts are merged in order (repeats are typically 1.5x the distinct grasps, cheaper to
/// keep than a hash set per part).
using GraspList = std::vector<FoundGrasp>;

/// Where sample_cell puts its grasps: a list (the canonical search) or the sink (streaming).
struct Output {
    GraspList* list = nullptr;
    GraspSink* sink = nullptr;
    int worker = 0;
    std::uint32_t item = 0;  ///< streaming: the work item the grasps are found in
    /// Streaming with a proven bound (SetBound): true if no grasp of these points can reach the
    /// sink's threshold (GraspSink::threshold), which is then told (GraspSink::pruned) so that the
    /// item is visited again should the threshold fall below the bound; the caller skips them.
    bool pruned(const SetBound* bound, const std::uint32_t* members, std::size_t count,
                const Eigen::Vector3d& centre) const {
        if (!bound || !sink) return false;
        const double threshold = sink->threshold();
        if (!(threshold > 0.0)) return false;
        const double b = (*bound)(members, count, &centre);
        if (b >= threshold) return false;
        sink->pruned(worker, item, b);
        return true;
    }
    bool pruned(const SetBound* bound, const std::vector<std::uint32_t>& members,
                const Eigen::Vector3d& centre) const {
        return pruned(bound, members.data(), members.size(), centre);
    }
    /// The grasps found at sample `sample` of the cell with path `path`.
    void emit(const GraspList& batch, std::uint64_t path, int sample) {
        if (list)
            list->insert(list->end(), batch.begin(), batch.end());
        else
            sink->found(worker, batch.data(), batch.size(), item,
                        splitmix64(path ^ (0x9E3779B97F4A7C15ull * (sample + 1))));
    }
};

inline constexpr std::uint64_t kMinPending = std::uint64_t{1} << 20;  // 40 MB of raw grasps

enum StopReason : int { kRunning = 0, kMaxGrasps, kGraspLimit, kTimeBudget, kInterrupted };

struct Context {
    const SurfacePoints& points;
    const SearchParams& params;
    double cos_theta;  ///< cos θ', the certificate's cones (certificate_cos_half_angle)
    Clock::time_point start;
    /// Raw grasps allowed to wait for the merge: max_grasps_in_memory, but at least
    /// kMinPending so that a small limit is reached by the kept grasps, not by one cell's repeats.
    std::uint64_t max_pending;
    std::atomic<int> stop{kRunning};
    std::atomic<bool> found_any{false};
    std::atomic<std::int64_t> first_grasp_ns{-1};
    std::atomic<std::uint64_t> raw_found{0}, cells_searched{0}, cells_pruned{0};
    /// Streaming: the proven bound of what a set of points can yield (none: no pruning), and the
    /// cells and sample points it skipped.
    const SetBound* set_bound = nullptr;
    std::atomic<std::uint64_t> cells_bounded{0}, samples_bounded{0}, samples_capped{0};
    // Grasps held: raw ones (repeats included) merged and freed, and distinct ones kept.
    std::atomic<std::uint64_t> raw_released{0}, merged{0};

    /// Raw grasps in lists not merged yet.
    std::uint64_t pending() const {
        return raw_found.load(std::memory_order_relaxed) -
               raw_released.load(std::memory_order_relaxed);
    }
    bool should_stop() {
        if (stop.load(std::memory_order_relaxed) != kRunning) return true;
        // The kept grasps stop the run themselves, at exactly max_grasps_in_memory (see the merge);
        // this bounds the repeats waiting for the merge.
        if (pending() > max_pending) {
            request_stop(kGraspLimit);
            return true;
        }
        if (params.cancel && params.cancel->load(std::memory_order_relaxed)) {
            request_stop(kInterrupted);
            return true;
        }
        if (params.time_budget_s > 0.0 &&
            std::chrono::duration<double>(Clock::now() - start).count() > params.time_budget_s) {
            request_stop(kTimeBudget);
            return true;
        }
        return false;
    }
    void request_stop(int reason) {
        int expected = kRunning;
        stop.compare_exchange_strong(expected, reason);
    }
    void note_found() {
        if (!found_any.exchange(true)) {
            const Clock::time_point from =
                params.timed_from == Clock::time_point{} ? start : params.timed_from;
            first_grasp_ns =
                std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - from).count();
        }
    }
};

/// One cell of the partition with the points whose axes penetrate it (ascending).
struct CellPoints {
    std::uint32_t index;
    std::vector<std::uint32_t> points;
};

/// Hits grouped by cell with a counting sort (group_by_cell): cell c's points are
/// points[start[c], start[c + 1]), ascending, repeats possible.
struct GroupedHits {
    std::vector<std::uint32_t> points, start, fill;
    std::vector<std::uint32_t> cells;  ///< the cells with >= 4 hits, ascending

    std::size_t hits(std::uint32_t c) const { return start[c + 1] - start[c]; }
    /// Cell c's points, each once (a line walked twice through one cell, which it cannot but
    /// for rounding, counts once).
    CellPoints cell(std::uint32_t c) const {
        CellPoints cp{c, {}};
        cp.points.reserve(hits(c));
        std::unique_copy(points.data() + start[c], points.data() + start[c + 1],
                         std::back_inserter(cp.points));
        return cp;
    }
};

/// Per-thread buffers of the hot loop; the enumeration polls the run's stop conditions.
struct Workspace {
    explicit Workspace(Context& ctx) {
        enumeration.stop = [&ctx] { return ctx.should_stop(); };
    }
    std::vector<std::uint32_t> cells;
    std::vector<std::uint64_t> hits;  // partition: (cell, point) pairs
    GroupedHits grouped;              // partition: its counting sort
    std::vector<Eigen::Vector3d> normals, directions;
    std::vector<std::uint32_t> members;
    std::vector<SpanningQuad> quads;
    std::vector<std::pair<std::uint64_t, std::size_t>> found_order, ranked;
    GraspList batch;
    EnumerationWorkspace enumeration;
};

/// Starts a search's worker threads from a thread of its own, so that the caller can go on with
/// the top-level partition and its first cells meanwhile. In a process's first search TBB's
/// scheduler and a fresh arena cost more than the partition itself (about 1.5 ms and 0.9 ms on
/// the benchmark machine, where a thread costs 0.1 ms to start), and they were on the way to the
/// first grasp. The caller never enters the arena: the starter thread does, as its master.
class ParallelStart {
  public:
    /// Top-level cells crossed by fewer axes than this are the caller's to take before the arena
    /// runs: a few ms at most, so that the caller does not keep a big cell while the workers idle.
    static constexpr std::size_t kSmallCell = 64;

    /// Begins the arena of `threads` worker slots (0 = all cores) on the starter thread, after
    /// `prelude` (if any): a share of the caller's first work, see wait_prelude.
    explicit ParallelStart(int threads, std::function<void()> prelude = {})
        : arena_(threads > 0 ? threads : tbb::task_arena::automatic),
          prelude_(std::move(prelude)),
          thread_([this] { start(); }) {}
    ~ParallelStart() { join(); }
    ParallelStart(const ParallelStart&) = delete;
    ParallelStart& operator=(const ParallelStart&) = delete;

    /// Has the starter thread run `body(arena)` once the arena is up; call once.
    void run(std::function<void(tbb::task_arena&)> body) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            body_ = std::move(body);
            given_ = true;
        }
        given_cv_.notify_one();
    }
    /// Waits for the prelude (false if it threw: wait() rethrows).
    bool wait_prelude() {
        std::unique_lock<std::mutex> lock(mutex_);
        prelude_cv_.wait(lock, [this] { return prelude_done_; });
        return !error_;
    }
    /// Called by the body's workers as they begin: the caller stops taking cells.
    void note_running() { running_.store(true, std::memory_order_release); }
    /// The body's workers have begun, or it is over.
    bool running() const { return running_.load(std::memory_order_acquire); }
    /// Waits for the body (an empty one if run was never called); rethrows what it threw.
    void wait() {
        join();
        if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    }
    /// Runs `serial` (the caller's share while the arena starts); if it throws, stops the run
    /// with `stop` and waits for the body before the exception leaves (the body uses the
    /// caller's state), then rethrows.
    template <class Serial, class Stop>
    void guarded(Serial&& serial, Stop&& stop) {
        try {
            serial();
        } catch (...) {
            stop();
            join();
            throw;
        }
    }

  private:
    void join() {
        if (!thread_.joinable()) return;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            given_ = true;
        }
        given_cv_.notify_one();
        thread_.join();
    }
    void start() {
        try {
            if (prelude_) prelude_();
        } catch (...) {
            error_ = std::current_exception();
            note_running();  // before the caller hears of it: it stops taking cells
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            prelude_done_ = true;
        }
        prelude_cv_.notify_all();
        if (error_) return;
        try {
            arena_.initialize();
            std::function<void(tbb::task_arena&)> body;
            {
                std::unique_lock<std::mutex> lock(mutex_);
                given_cv_.wait(lock, [this] { return given_; });
                body = std::move(body_);
            }
            if (body) body(arena_);
        } catch (...) {
            error_ = std::current_exception();
        }
        note_running();
    }

    tbb::task_arena arena_;
    std::function<void()> prelude_;
    std::mutex mutex_;
    std::condition_variable given_cv_, prelude_cv_;
    bool prelude_done_ = false;
    std::function<void(tbb::task_arena&)> body_;
    bool given_ = false;
    std::atomic<bool> running_{false};
    std::exception_ptr error_;
    std::thread thread_;  // last: it starts once the members above exist
};

/// The (cell, point) hits of the axes of points [first, last) in `cube`'s m^3 cells, appended to
/// `hits` in the points' order (`cells`: a buffer).
inline void append_hits(const Context& ctx, const std::uint32_t* first, const std::uint32_t* last,
                        const Cube& cube, std::vector<std::uint32_t>& cells,
                        std::vector<std::uint64_t>& hits) {
    const int m = ctx.params.subdivision;
    // A line crosses at most 3m cells (traverse_line): no reallocation on the way.
    hits.reserve(hits.size() + static_cast<std::size_t>(last - first) * (3 * m + 3));
    for (const std::uint32_t* s = first; s != last; ++s) {
        cells.clear();
        traverse_line(cube, m, ctx.points.positions[*s], ctx.points.normals[*s], cells);
        for (const std::uint32_t c : cells) hits.push_back(std::uint64_t{c} << 32 | *s);
    }
}

/// Groups the hits of `parts`, taken in turn (each part's points all after those of the parts
/// before it), by cell of the m^3: a counting sort, two passes, stable, so that each cell's points
/// stay ascending. A comparison sort of the top level's hits (~25 a point) was most of the time
/// to the first grasp (1.3 ms of 3 at 1200 points).
inline void group_by_cell(const Context& ctx, std::vector<std::uint64_t>* const* parts,
                          std::size_t num_parts, GroupedHits& out) {
    const auto m = static_cast<std::uint32_t>(ctx.params.subdivision);
    const std::uint32_t cells = m * m * m;
    std::size_t total = 0;
    for (std::size_t k = 0; k < num_parts; ++k) total += parts[k]->size();
    out.start.assign(cells + 1, 0);
    for (std::size_t k = 0; k < num_parts; ++k)
        for (const std::uint64_t h : *parts[k]) ++out.start[(h >> 32) + 1];
    out.cells.clear();
    for (std::uint32_t c = 0; c < cells; ++c) {
        if (out.start[c + 1] >= 4) out.cells.push_back(c);
        out.start[c + 1] += out.start[c];
    }
    out.points.resize(total);
    out.fill.assign(out.start.begin(), out.start.end() - 1);
    for (std::size_t k = 0; k < num_parts; ++k)
        for (const std::uint64_t h : *parts[k])
            out.points[out.fill[h >> 32]++] = static_cast<std::uint32_t>(h & 0xFFFFFFFFu);
}

/// The cells with >= 4 points among the hits, by index, each cell's points ascending: the
/// counting sort (group_by_cell) when the hits are many for the m^3 cells, else a sort of the
/// hits (which it reorders). Both give the same cells in the same order.
inline std::vector<CellPoints> group_hits(const Context& ctx, Workspace& ws,
                                          std::vector<std::uint64_t>& hits) {
    const auto m = static_cast<std::uint32_t>(ctx.params.subdivision);
    std::vector<CellPoints> out;
    if (hits.size() >= m * m * m / 4) {
        std::vector<std::uint64_t>* const parts[] = {&hits};
        group_by_cell(ctx, parts, 1, ws.grouped);
        for (const std::uint32_t c : ws.grouped.cells) {
            CellPoints cp = ws.grouped.cell(c);
            if (cp.points.size() >= 4) out.push_back(std::move(cp));
        }
        return out;
    }
    std::sort(hits.begin(), hits.end());
    for (std::size_t i = 0; i < hits.size();) {
        std::size_t j = i;
        const auto cell = static_cast<std::uint32_t>(hits[i] >> 32);
        CellPoints cp{cell, {}};
        for (; j < hits.size() && (hits[j] >> 32) == cell; ++j) {
            const auto s = static_cast<std::uint32_t>(hits[j] & 0xFFFFFFFFu);
            if (cp.points.empty() || cp.points.back() != s) cp.points.push_back(s);
        }
        if (cp.points.size() >= 4) out.push_back(std::move(cp));
        i = j;
    }
    return out;
}

/// The top level's partition (line 3 at d = 1) for a cube of side 2x the object, ~25 hits a
/// point: the points' lines are walked in chunks, by the caller and by a ParallelStart's prelude
/// (whichever is free: that thread starts late, ~0.3 ms on the benchmark machine), and then
/// grouped by cell. Each cell's point list is made only when the cell is taken
/// (GroupedHits::cell), by its worker: a thousand small allocations fewer before the first grasp.
class TopLevelWalk {
  public:
    TopLevelWalk(const Context& ctx, const Cube& cube)
        : ctx_(ctx), cube_(cube), chunks_((ctx.points.size() + kChunk - 1) / kChunk) {}
    /// Walks chunks until none is left (`cells`: a buffer of the calling thread).
    void walk(std::vector<std::uint32_t>& cells) {
        const auto n = static_cast<std::uint32_t>(ctx_.points.size());
        std::vector<std::uint32_t> ids;
        for (std::size_t c; (c = next_.fetch_add(1)) < chunks_.size();) {
            ids.clear();
            for (auto s = static_cast<std::uint32_t>(c * kChunk); s < n && ids.size() < kChunk; ++s)
                ids.push_back(s);
            append_hits(ctx_, ids.data(), ids.data() + ids.size(), cube_, cells, chunks_[c]);
        }
    }
    /// Once every chunk is walked: the hits grouped by cell.
    void group(GroupedHits& out) {
        std::vector<std::vector<std::uint64_t>*> parts;
        for (auto& h : chunks_) parts.push_back(&h);
        group_by_cell(ctx_, parts.data(), parts.size(), out);
    }

  private:
    static constexpr std::size_t kChunk = 128;
    const Context& ctx_;
    Cube cube_;
    std::vector<std::vector<std::uint64_t>> chunks_;
    std::atomic<std::size_t> next_{0};
};

/// Line 3 of fc_grasp_search: T_j for every cell C_j of C with |T_j| >= 4 (line 4), by index,
/// each T_j ascending. `points` must be ascending (every caller's are).
inline std::vector<CellPoints> partition(const Context& ctx, Workspace& ws,
                                         const std::vector<std::uint32_t>& points,
                                         const Cube& cube) {
    assert(std::is_sorted(points.begin(), points.end()));
    ws.hits.clear();
    append_hits(ctx, points.data(), points.data() + points.size(), cube, ws.cells, ws.hits);
    return group_hits(ctx, ws, ws.hits);
}

/// Line 5: the cell's normals positively span R^3.
inline bool spanning_cell(Context& ctx, Workspace& ws, const CellPoints& cell) {
    ws.normals.clear();
    for (const std::uint32_t s : cell.points) ws.normals.push_back(ctx.points.normals[s]);
    const bool spans = positively_spans(ws.normals);
    (spans ? ctx.cells_searched : ctx.cells_pruned).fetch_add(1, std::memory_order_relaxed);
    return spans;
}

/// SearchParams::max_sample_members: keeps the `cap` members of a sample with the smallest hashes
/// of (cell path, sample, point), in their ascending order, with their directions.
inline void keep_random_members(Workspace& ws, std::size_t cap, std::uint64_t path, int sample) {
    const std::uint64_t salt = splitmix64(path ^ (0xA24BAED4963EE407ull * (sample + 1)));
    ws.ranked.clear();
    for (std::size_t k = 0; k < ws.members.size(); ++k)
        ws.ranked.emplace_back(splitmix64(salt ^ ws.members[k]), k);
    std::nth_element(ws.ranked.begin(), ws.ranked.begin() + static_cast<std::ptrdiff_t>(cap),
                     ws.ranked.end());
    ws.ranked.resize(cap);
    std::sort(ws.ranked.begin(), ws.ranked.end(),
              [](const auto& a, const auto& b) { return a.second < b.second; });
    for (std::size_t k = 0; k < cap; ++k) {
        ws.members[k] = ws.members[ws.ranked[k].second];
        ws.directions[k] = ws.directions[ws.ranked[k].second];
    }
    ws.members.resize(cap);
    ws.directions.resize(cap);
}

/// Sample points with fewer members than this are enumerated without the proven bound.
inline constexpr std::size_t kBoundMembers = 8;

/// Streaming with a proven bound: a cell none of whose grasps can reach the sink's threshold.
inline bool bounded_cell(Context& ctx, const Output& out, const CellPoints& cell,
                         const Cube& cube) {
    if (!out.pruned(ctx.set_bound, cell.points, cube.center())) return false;
    ctx.cells_bounded.fetch_add(1, std::memory_order_relaxed);
    return true;
}

/// Lines 6-10: K random points p in the cell, M = the points whose double cones contain p, and
/// every positively spanning 4-set of M (Section III-C) as a certified grasp. False if the run
/// was stopped before the cell's samples were done.
inline bool sample_cell(Context& ctx, Workspace& ws, const CellPoints& cell, const Cube& cube,
                        std::uint64_t path, Output& out) {
    CellRng rng(path);
    const auto& P = ctx.points.positions;
    const auto& N = ctx.points.normals;
    for (int i = 0; i < ctx.params.samples_per_cell; ++i) {
        const double u = rng.uniform(), v = rng.uniform(), w = rng.uniform();
        const Eigen::Vector3d p = cube.min_corner + cube.side * Eigen::Vector3d(u, v, w);
        ws.members.clear();
        ws.directions.clear();
        for (const std::uint32_t s : cell.points) {
            const Eigen::Vector3d d = p - P[s];
            const double along = d.dot(N[s]);
            const double length = d.norm();
            // Double-sided cone: the line through s and p is within θ' of the axis.
            if (!(std::abs(along) > ctx.cos_theta * length)) continue;
            ws.members.push_back(s);
            // v(s): along the line, into the object (v · n >= 0).
            ws.directions.push_back((along >= 0.0 ? d : Eigen::Vector3d(-d)) / length);
        }
        if (ws.members.size() < 4) continue;
        const auto cap = static_cast<std::size_t>(ctx.params.max_sample_members);
        if (cap > 0 && ws.members.size() > cap) {
            keep_random_members(ws, cap, path, i);
            ctx.samples_capped.fetch_add(1, std::memory_order_relaxed);
        }
        // Small sets are cheaper to enumerate than to bound (the pool bounds their grasps).
        if (ws.members.size() >= kBoundMembers && out.pruned(ctx.set_bound, ws.members, p)) {
            ctx.samples_bounded.fetch_add(1, std::memory_order_relaxed);
            continue;
        }
        ws.quads.clear();
        find_equilibrium_grasps(ws.directions, ctx.params.enumeration, ws.enumeration, ws.quads);
        // The enumeration polls should_stop on large sets and may have returned part of them.
        if (ctx.stop.load(std::memory_order_relaxed) != kRunning) return false;
        if (ws.quads.empty()) continue;
        ctx.raw_found.fetch_add(ws.quads.size(), std::memory_order_relaxed);
        ctx.note_found();
        // At one p the 4-sets go in ascending order of their indices, whatever the method.
        ws.found_order.clear();
        for (std::size_t q = 0; q < ws.quads.size(); ++q) {
            ContactIndices idx;
            for (int k = 0; k < 4; ++k) idx[k] = ws.members[ws.quads[q].local[k]];
            ws.found_order.emplace_back(key_of(idx), q);
        }
        std::sort(ws.found_order.begin(), ws.found_order.end());
        ws.batch.clear();
        for (const auto& [key, q] : ws.found_order) {
            FoundGrasp g;
            for (int k = 0; k < 4; ++k) g.indices[k] = ws.members[ws.quads[q].local[k]];
            g.certificate.point = p;
            ws.batch.push_back(g);
        }
        out.emit(ws.batch, path, i);
    }
    return true;
}

/// fc_grasp_search(T, C, d), sequentially. False if the run was stopped before it finished.
inline bool search_cube(Context& ctx, Workspace& ws, const std::vector<std::uint32_t>& points,
                        const Cube& cube, int depth, std::uint64_t path, Output& out) {
    if (depth > ctx.params.depth) return true;
    for (const CellPoints& cell : partition(ctx, ws, points, cube)) {
        if (ctx.should_stop()) return false;
        const Cube sub = cube.cell(cell.index, ctx.params.subdivision);
        if (!spanning_cell(ctx, ws, cell) || bounded_cell(ctx, out, cell, sub)) continue;
        const std::uint64_t sub_path = child_path(path, cell.index);
        if (!sample_cell(ctx, ws, cell, sub, sub_path, out)) return false;
        if (!search_cube(ctx, ws, cell.points, sub, depth + 1, sub_path, out)) return false;
    }
    return true;
}

/// fc_grasp_search's checks of its input (InputError naming the point or parameter, as its doc
/// says); a copy with renormalised normals when some needed it.
std::optional<SurfacePoints> checked_input(const SurfacePoints& input, const SearchParams& params);

}  // namespace fcgrasp::search_detail
