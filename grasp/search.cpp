#include "grasp/search.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "grasp/error.hpp"
#include "grasp/numeric.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

using Clock = std::chrono::steady_clock;

using detail::splitmix64;

/// The path of a child cell: a hash of its parent's path and its index.
std::uint64_t child_path(std::uint64_t parent, std::uint32_t index) {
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

/// A grasp's identity: its four ascending indices, 16 bits each, the first in the highest bits so
/// that keys sort lexicographically (never 0: the last index is >= 3).
std::uint64_t key_of(const ContactIndices& q) {
    return std::uint64_t{q[0]} << 48 | std::uint64_t{q[1]} << 32 | std::uint64_t{q[2]} << 16 |
           std::uint64_t{q[3]};
}

/// Open-addressing set of non-zero 64-bit keys: the dedup set, whose memory grows with the
/// number of distinct grasps (16 bytes per grasp at the maximum load of 1/2).
class KeySet {
  public:
    /// Inserts key; false if it was already present.
    bool insert(std::uint64_t key) {
        if (2 * (size_ + 1) > slots_.size()) grow();
        std::size_t i = splitmix64(key) & (slots_.size() - 1);
        while (slots_[i] != 0) {
            if (slots_[i] == key) return false;
            i = (i + 1) & (slots_.size() - 1);
        }
        slots_[i] = key;
        ++size_;
        return true;
    }

  private:
    void grow() {
        std::vector<std::uint64_t> old = std::move(slots_);
        slots_.assign(std::max<std::size_t>(64, old.size() * 2), 0);
        size_ = 0;
        for (const std::uint64_t k : old)
            if (k != 0) insert(k);
    }
    std::vector<std::uint64_t> slots_;
    std::size_t size_ = 0;
};

/// Grasps of one part of the search in canonical order, repeats included: they are dropped once,
/// when the parts are merged in order (repeats are typically 1.5x the distinct grasps, cheaper to
/// keep than a hash set per part).
using GraspList = std::vector<FoundGrasp>;

constexpr std::uint64_t kMinPending = std::uint64_t{1} << 20;  // 40 MB of raw grasps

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
    EnumerationWorkspace enumeration;
};

/// One cell of the partition with the points whose axes penetrate it (ascending).
struct CellPoints {
    std::uint32_t index;
    std::vector<std::uint32_t> points;
};

/// Line 3 of fc_grasp_search: T_j for every cell C_j of C with |T_j| >= 4 (line 4), by index.
std::vector<CellPoints> partition(const Context& ctx, Workspace& ws,
                                  const std::vector<std::uint32_t>& points, const Cube& cube) {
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
bool spanning_cell(Context& ctx, Workspace& ws, const CellPoints& cell) {
    ws.normals.clear();
    for (const std::uint32_t s : cell.points) ws.normals.push_back(ctx.points.normals[s]);
    const bool spans = positively_spans(ws.normals);
    (spans ? ctx.cells_searched : ctx.cells_pruned).fetch_add(1, std::memory_order_relaxed);
    return spans;
}

/// Lines 6-10: K random points p in the cell, M = the points whose double cones contain p, and
/// every positively spanning 4-set of M (Section III-C) as a certified grasp. False if the run
/// was stopped before the cell's samples were done.
bool sample_cell(Context& ctx, Workspace& ws, const CellPoints& cell, const Cube& cube,
                 std::uint64_t path, GraspList& out) {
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
        for (const auto& [key, q] : ws.found_order) {
            FoundGrasp g;
            for (int k = 0; k < 4; ++k) g.indices[k] = ws.members[ws.quads[q].local[k]];
            g.certificate.point = p;
            out.push_back(g);
        }
    }
    return true;
}

/// fc_grasp_search(T, C, d), sequentially. False if the run was stopped before it finished.
bool search_cube(Context& ctx, Workspace& ws, const std::vector<std::uint32_t>& points,
                 const Cube& cube, int depth, std::uint64_t path, GraspList& out) {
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

SearchResult fc_grasp_search(const SurfacePoints& input, const SearchParams& params) {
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
    const std::optional<SurfacePoints> renormalised = checked_points(input);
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

    tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
    const int workers = arena.max_concurrency();

    // Top level (d = 1) is partitioned once; its cells are then taken in index order by the
    // workers, so early stops waste little, and a big cell's sub-cells are shared out.
    std::vector<std::uint32_t> all(points.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    Workspace top_ws(ctx);
    const std::vector<CellPoints> top = partition(ctx, top_ws, all, stats.initial_cube);

    struct TopResult {
        std::vector<GraspList> parts;  // the cell's own samples, then each sub-cell's subtree
        bool done = false, complete = false;
    };
    std::vector<TopResult> results(top.size());
    std::atomic<std::size_t> next{0};
    std::mutex merge_mutex;
    std::size_t frontier = 0;  // results[0, frontier) are merged into `merged`
    std::vector<FoundGrasp> merged;
    KeySet merged_keys;
    bool frontier_blocked = false;
    const std::uint64_t wanted = params.max_grasps > 0 ? params.max_grasps : UINT64_MAX;
    const std::uint64_t goal = std::min(wanted, params.max_grasps_in_memory);
    const int goal_reason = goal < wanted ? kGraspLimit : kMaxGrasps;

    const auto merge_ready = [&]() {
        std::lock_guard<std::mutex> lock(merge_mutex);
        while (!frontier_blocked && frontier < results.size() && results[frontier].done) {
            TopResult& r = results[frontier];
            if (!r.complete) {
                frontier_blocked = true;
                break;
            }
            for (GraspList& part : r.parts) {
                for (const FoundGrasp& g : part) {
                    if (merged.size() >= goal) break;
                    if (merged_keys.insert(key_of(g.indices))) merged.push_back(g);
                }
                ctx.raw_released.fetch_add(part.size(), std::memory_order_relaxed);
                GraspList().swap(part);
            }
            ++frontier;
            ctx.merged.store(merged.size(), std::memory_order_relaxed);
            if (merged.size() >= goal) {
                ctx.request_stop(goal_reason);
                frontier_blocked = true;
            }
        }
    };

    // Progress: at most every 0.5 s, by whichever worker claims the next report time.
    constexpr std::int64_t kReportEveryNs = 500'000'000;
    std::atomic<std::uint64_t> cells_done{0};
    std::atomic<std::int64_t> next_report_ns{kReportEveryNs};
    std::mutex progress_mutex;
    const auto report = [&](bool last) {
        const auto now_ns = [&] {
            return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - ctx.start)
                .count();
        };
        if (!last) {
            std::int64_t due = next_report_ns.load(std::memory_order_relaxed);
            if (now_ns() < due ||
                !next_report_ns.compare_exchange_strong(due, now_ns() + kReportEveryNs))
                return;
        }
        // Read under the lock so that serialised calls see non-decreasing numbers.
        std::lock_guard<std::mutex> lock(progress_mutex);
        params.progress(SearchProgress{cells_done.load(), top.size(), ctx.merged.load(),
                                       last ? stats.search_s : now_ns() * 1e-9});
    };

    const auto process_top = [&](std::size_t t) {
        Workspace ws(ctx);
        const CellPoints& cell = top[t];
        TopResult& r = results[t];
        r.complete = true;
        if (ctx.should_stop()) {
            r.complete = false;
        } else if (spanning_cell(ctx, ws, cell)) {
            const Cube cube = stats.initial_cube.cell(cell.index, params.subdivision);
            const std::uint64_t path = child_path(root_path, cell.index);
            r.parts.emplace_back();
            if (!sample_cell(ctx, ws, cell, cube, path, r.parts.back())) {
                r.complete = false;
            } else if (params.depth >= 2) {
                const std::vector<CellPoints> children = partition(ctx, ws, cell.points, cube);
                std::vector<GraspList> lists(children.size());
                std::vector<char> finished(children.size(), 0);
                // Isolated, so a thread waiting here never picks up another top-level cell.
                tbb::this_task_arena::isolate([&] {
                    tbb::parallel_for(std::size_t{0}, children.size(), [&](std::size_t c) {
                        Workspace cws(ctx);
                        const CellPoints& child = children[c];
                        if (ctx.should_stop()) return;
                        if (!spanning_cell(ctx, cws, child)) {
                            finished[c] = 1;
                            return;
                        }
                        const Cube sub = cube.cell(child.index, params.subdivision);
                        const std::uint64_t sub_path = child_path(path, child.index);
                        finished[c] =
                            sample_cell(ctx, cws, child, sub, sub_path, lists[c]) &&
                            search_cube(ctx, cws, child.points, sub, 3, sub_path, lists[c]);
                    });
                });
                for (std::size_t c = 0; c < children.size(); ++c) {
                    if (!finished[c]) {
                        r.complete = false;
                        break;
                    }
                    r.parts.push_back(std::move(lists[c]));
                }
            }
        }
        {
            std::lock_guard<std::mutex> lock(merge_mutex);
            r.done = true;
        }
        merge_ready();
        if (r.complete) cells_done.fetch_add(1);
        if (params.progress) report(false);
    };

    // Holds back new top-level cells while the finished cells waiting behind the frontier hold
    // half the memory limit in repeats: the frontier's cell (always being worked on) then merges
    // and frees them, so the limit is reached by the kept grasps, deterministically, and not by
    // how far the other workers ran ahead.
    const auto wait_for_merge = [&] {
        while (ctx.pending() > ctx.max_pending / 2 && !ctx.should_stop())
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
    };

    arena.execute([&] {
        tbb::parallel_for(
            0, workers,
            [&](int) {
                for (std::size_t t;;) {
                    wait_for_merge();
                    if ((t = next.fetch_add(1)) >= top.size()) break;
                    process_top(t);
                }
            },
            tbb::simple_partitioner());
    });
    merge_ready();

    // Top-level cells without 4 axes are trivially complete; count the finished prefix of all m^3.
    stats.cells_completed =
        frontier == top.size() ? stats.top_level_cells : std::uint64_t{top[frontier].index};
    static const char* const kReasons[] = {"", "max_grasps", "grasp_limit", "time_budget",
                                           "interrupted"};
    if (merged.size() >= goal)
        stats.stopped_early = kReasons[goal_reason];
    else if (ctx.stop != kRunning && frontier < top.size())
        stats.stopped_early = kReasons[ctx.stop.load()];
    result.grasps = std::move(merged);

    stats.num_grasps = result.grasps.size();
    stats.raw_found = ctx.raw_found;
    stats.cells_searched = ctx.cells_searched;
    stats.cells_pruned = ctx.cells_pruned;
    stats.first_grasp_s = ctx.first_grasp_ns >= 0 ? ctx.first_grasp_ns * 1e-9 : -1.0;
    stats.search_s = std::chrono::duration<double>(Clock::now() - ctx.start).count();
    if (params.progress) report(true);
    return result;
}

}  // namespace fcgrasp
