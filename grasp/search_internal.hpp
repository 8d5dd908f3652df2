#pragma once
/// The search's pieces (internal to grasp/), shared by the canonical search (search.cpp) and the
/// streaming one (streaming_search.cpp): Section III's partition, the spanning test of a cell, the
/// K samples of a cell and the depth-first recursion.
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

#include "grasp/grasp_keys.hpp"
#include "grasp/numeric.hpp"
#include "grasp/search.hpp"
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
            first_grasp_ns =
                std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
        }
    }
};

/// Per-thread buffers of the hot loop; the enumeration polls the run's stop conditions.
struct Workspace {
    explicit Workspace(Context& ctx) {
        enumeration.stop = [&ctx] { return ctx.should_stop(); };
    }
    std::vector<std::uint32_t> cells;
    std::vector<Eigen::Vector3d> normals, directions;
    std::vector<std::uint32_t> members;
    std::vector<SpanningQuad> quads;
    std::vector<std::pair<std::uint64_t, std::size_t>> found_order;
    GraspList batch;
    EnumerationWorkspace enumeration;
};

/// One cell of the partition with the points whose axes penetrate it (ascending).
struct CellPoints {
    std::uint32_t index;
    std::vector<std::uint32_t> points;
};

/// Line 3 of fc_grasp_search: T_j for every cell C_j of C with |T_j| >= 4 (line 4), by index.
inline std::vector<CellPoints> partition(const Context& ctx, Workspace& ws,
                                         const std::vector<std::uint32_t>& points,
                                         const Cube& cube) {
    std::vector<std::uint64_t> hits;
    hits.reserve(points.size() * 2 * ctx.params.subdivision);
    for (const std::uint32_t s : points) {
        ws.cells.clear();
        traverse_line(cube, ctx.params.subdivision, ctx.points.positions[s], ctx.points.normals[s],
                      ws.cells);
        for (const std::uint32_t c : ws.cells) hits.push_back(std::uint64_t{c} << 32 | s);
    }
    std::sort(hits.begin(), hits.end());
    std::vector<CellPoints> out;
    for (std::size_t i = 0; i < hits.size();) {
        std::size_t j = i;
        const auto cell = static_cast<std::uint32_t>(hits[i] >> 32);
        while (j < hits.size() && (hits[j] >> 32) == cell) ++j;
        if (j - i >= 4) {
            CellPoints cp{cell, {}};
            cp.points.reserve(j - i);
            for (std::size_t k = i; k < j; ++k) {
                const auto s = static_cast<std::uint32_t>(hits[k] & 0xFFFFFFFFu);
                // A line walked twice through one cell (it cannot, but rounding) counts once.
                if (cp.points.empty() || cp.points.back() != s) cp.points.push_back(s);
            }
            if (cp.points.size() >= 4) out.push_back(std::move(cp));
        }
        i = j;
    }
    return out;
}

/// Line 5: the cell's normals positively span R^3.
inline bool spanning_cell(Context& ctx, Workspace& ws, const CellPoints& cell) {
    ws.normals.clear();
    for (const std::uint32_t s : cell.points) ws.normals.push_back(ctx.points.normals[s]);
    const bool spans = positively_spans(ws.normals);
    (spans ? ctx.cells_searched : ctx.cells_pruned).fetch_add(1, std::memory_order_relaxed);
    return spans;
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
        if (!spanning_cell(ctx, ws, cell)) continue;
        const Cube sub = cube.cell(cell.index, ctx.params.subdivision);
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
