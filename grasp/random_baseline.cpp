#include "grasp/random_baseline.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <unordered_set>

#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/numeric.hpp"

namespace fcgrasp {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::uint64_t kBlock = 1024;

/// The next output of the splitmix64 generator with this state.
std::uint64_t next_random(std::uint64_t& state) {
    const std::uint64_t out = detail::splitmix64(state);
    state += detail::kSplitmix64Gamma;
    return out;
}

/// Uniform integer in [0, n) by multiply-shift of 32 random bits (bias < n / 2^32, negligible).
std::uint32_t below(std::uint64_t& state, std::uint32_t n) {
    return static_cast<std::uint32_t>(((next_random(state) >> 32) * n) >> 32);
}

/// True if some open half-space {u · f > 0} contains all four cones: u · n_i > sin θ for all i.
bool cones_in_half_space(const std::array<Eigen::Vector3d, 4>& n, double sin_theta) {
    const Eigen::Vector3d mean = (n[0] + n[1] + n[2] + n[3]).normalized();
    const auto contains_all = [&](const Eigen::Vector3d& u) {
        for (const auto& ni : n)
            if (!(u.dot(ni) > sin_theta)) return false;
        return true;
    };
    if (mean.allFinite() && contains_all(mean)) return true;
    for (const auto& ni : n)
        if (contains_all(ni)) return true;
    return false;
}

struct BlockResult {
    std::vector<ContactIndices> grasps;
    std::uint64_t tests = 0, prefiltered = 0;
    bool done = false;
};

}  // namespace

void RandomBaselineParams::validate() const {
    if (!(half_angle_deg > 0.0 && half_angle_deg < 90.0))
        throw InputError("half_angle_deg",
                         "= " + std::to_string(half_angle_deg) + " must be in (0, 90)");
    if (!(time_budget_s >= 0.0) || !std::isfinite(time_budget_s))
        throw InputError("time_budget_s", "must be >= 0");
    if (time_budget_s == 0.0 && max_tests == 0)
        throw InputError("method", "random needs --time-budget-s or --max-tests to end");
    if (threads < 0) throw InputError("threads", "must be >= 0 (0 = all cores)");
    if (cone_edges < 3) throw InputError("cone_edges", "must be >= 3");
}

RandomBaselineResult random_baseline(const SurfacePoints& points,
                                     const RandomBaselineParams& params) {
    params.validate();
    if (points.size() < 4 || points.size() > 65535)
        throw InputError("points", "the random search needs 4..65535 points, got " +
                                       std::to_string(points.size()));
    const auto n = static_cast<std::uint32_t>(points.size());
    const auto start = Clock::now();
    const WrenchFrame frame = WrenchFrame::of(points);
    ForceClosureParams fc;
    fc.half_angle_deg = params.half_angle_deg;
    fc.cone_edges = params.cone_edges;
    const double sin_theta = std::sin(params.half_angle_deg * detail::kPi / 180.0);

    // Blocks are created as they are claimed; a time-budgeted run has no fixed count.
    const std::uint64_t max_blocks =
        params.max_tests > 0 ? (params.max_tests + kBlock - 1) / kBlock : (1ull << 40);
    std::vector<BlockResult> blocks;
    blocks.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(max_blocks, 1 << 20)));
    std::mutex blocks_mutex;
    std::atomic<std::uint64_t> next{0}, distinct_hint{0};
    std::atomic<bool> stop{false};
    std::atomic<int> reason{0};  // 1 time_budget, 2 interrupted, 3 max_grasps
    std::atomic<std::int64_t> first_ns{-1};

    const auto elapsed = [&] {
        return std::chrono::duration<double>(Clock::now() - start).count();
    };
    const auto run_block = [&](std::uint64_t b, BlockResult& out) {
        std::uint64_t state = params.seed * 0x9E3779B97F4A7C15ull ^ (b + 1) * 0xD1B54A32D192ED03ull;
        const std::uint64_t count =
            params.max_tests > 0 ? std::min(kBlock, params.max_tests - b * kBlock) : kBlock;
        std::array<Eigen::Vector3d, 4> x, nrm;
        for (std::uint64_t t = 0; t < count; ++t) {
            if ((t & 63) == 0) {
                if (params.cancel && params.cancel->load()) {
                    reason = 2;
                    stop = true;
                }
                if (params.time_budget_s > 0 && elapsed() > params.time_budget_s) {
                    int expected = 0;
                    reason.compare_exchange_strong(expected, 1);
                    stop = true;
                }
                if (stop) return;
            }
            ContactIndices q;
            q[0] = below(state, n);
            do q[1] = below(state, n);
            while (q[1] == q[0]);
            do q[2] = below(state, n);
            while (q[2] == q[0] || q[2] == q[1]);
            do q[3] = below(state, n);
            while (q[3] == q[0] || q[3] == q[1] || q[3] == q[2]);
            std::sort(q.begin(), q.end());
            ++out.tests;
            for (int k = 0; k < 4; ++k) {
                x[k] = points.positions[q[k]];
                nrm[k] = points.normals[q[k]];
            }
            if (cones_in_half_space(nrm, sin_theta)) {
                ++out.prefiltered;
                continue;
            }
            if (!test_force_closure(x, nrm, frame, fc).force_closure) continue;
            out.grasps.push_back(q);
            std::int64_t expected = -1;
            first_ns.compare_exchange_strong(
                expected,
                std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count());
        }
        out.done = true;
        if (params.max_grasps > 0 &&
            distinct_hint.fetch_add(out.grasps.size()) + out.grasps.size() >=
                2 * params.max_grasps) {
            // Enough raw finds for the goal even after repeats; the exact cut is made in block
            // order below, at the first unfinished block.
            int expected = 0;
            reason.compare_exchange_strong(expected, 3);
            stop = true;
        }
    };

    tbb::task_arena arena(params.threads > 0 ? params.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(
            0, arena.max_concurrency(),
            [&](int) {
                while (!stop) {
                    const std::uint64_t b = next.fetch_add(1);
                    if (b >= max_blocks) return;
                    BlockResult local;
                    run_block(b, local);
                    std::lock_guard<std::mutex> lock(blocks_mutex);
                    if (blocks.size() <= b) blocks.resize(b + 1);
                    blocks[b] = std::move(local);
                }
            },
            tbb::simple_partitioner());
    });

    RandomBaselineResult result;
    std::unordered_set<std::uint64_t> seen;
    for (const BlockResult& block : blocks) {
        if (!block.done && reason == 3) break;  // keep the deterministic prefix of blocks
        result.tests += block.tests;
        result.prefiltered += block.prefiltered;
        for (const ContactIndices& q : block.grasps) {
            if (params.max_grasps > 0 && result.grasps.size() >= params.max_grasps) break;
            const std::uint64_t key = std::uint64_t{q[0]} | std::uint64_t{q[1]} << 16 |
                                      std::uint64_t{q[2]} << 32 | std::uint64_t{q[3]} << 48;
            if (seen.insert(key).second) result.grasps.push_back(q);
        }
    }
    if (params.max_grasps > 0 && result.grasps.size() >= params.max_grasps)
        result.stopped_early = "max_grasps";
    else if (reason == 1)
        result.stopped_early = "time_budget";
    else if (reason == 2)
        result.stopped_early = "interrupted";
    result.first_grasp_s = first_ns >= 0 ? first_ns * 1e-9 : -1.0;
    result.search_s = elapsed();
    return result;
}

}  // namespace fcgrasp
