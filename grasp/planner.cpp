#include "grasp/planner.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "grasp/error.hpp"
#include "grasp/quality.hpp"

namespace fcgrasp {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

std::array<Eigen::Vector3d, 4> gather(const std::vector<Eigen::Vector3d>& v,
                                      const ContactIndices& q) {
    return {v[q[0]], v[q[1]], v[q[2]], v[q[3]]};
}

bool better(const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.epsilon != b.epsilon) return a.epsilon > b.epsilon;
    return a.indices < b.indices;
}

}  // namespace

const char* to_string(SearchMethod method) {
    return method == SearchMethod::kPaper ? "paper" : "random";
}

SearchMethod parse_search_method(const std::string& s) {
    if (s == "paper") return SearchMethod::kPaper;
    if (s == "random") return SearchMethod::kRandom;
    throw InputError("method", "'" + s + "' is not a method; use paper or random");
}

void PlanParams::validate() const {
    search.validate();
    if (verify_cone_edges < 16)
        throw InputError("verify_cone_edges",
                         "= " + std::to_string(verify_cone_edges) + " must be >= 16");
    if (quality_cone_edges < 3)
        throw InputError("quality_cone_edges",
                         "= " + std::to_string(quality_cone_edges) + " must be >= 3");
    if (method == SearchMethod::kRandom && search.time_budget_s == 0.0 && max_tests == 0)
        throw InputError("method", "random needs a time budget or a maximum number of tests");
}

PlanResult plan_grasps(const SurfacePoints& points, const PlanParams& params) {
    params.validate();
    PlanResult result;
    PlanStats& stats = result.stats;
    result.frame = WrenchFrame::of(points);
    const auto start = Clock::now();
    const double cos_theta = std::cos(params.search.half_angle_deg * 3.14159265358979323846 / 180);

    // 1. Search, and the certificate of every grasp the paper's search returns.
    std::vector<PlannedGrasp> candidates;
    if (params.method == SearchMethod::kPaper) {
        SearchResult found = fc_grasp_search(points, params.search);
        stats.search = found.stats;
        stats.stopped_early = found.stats.stopped_early;
        stats.first_grasp_s = found.stats.first_grasp_s;
        stats.search_s = found.stats.search_s;
        std::vector<char> ok(found.grasps.size());
        tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                        : tbb::task_arena::automatic);
        arena.execute([&] {
            tbb::parallel_for(std::size_t{0}, found.grasps.size(), [&](std::size_t i) {
                ok[i] = check_certificate(points, found.grasps[i].indices,
                                          found.grasps[i].certificate, cos_theta);
            });
        });
        candidates.reserve(found.grasps.size());
        for (std::size_t i = 0; i < found.grasps.size(); ++i) {
            if (!ok[i]) {
                ++stats.failed_certificate;
                continue;
            }
            candidates.push_back({found.grasps[i].indices, found.grasps[i].certificate, 0.0});
        }
    } else {
        RandomBaselineParams rp;
        rp.half_angle_deg = params.search.half_angle_deg;
        rp.seed = params.search.seed;
        rp.threads = params.search.threads;
        rp.time_budget_s = params.search.time_budget_s;
        rp.max_tests = params.max_tests;
        rp.max_grasps = params.search.max_grasps;
        rp.cone_edges = params.verify_cone_edges;
        rp.cancel = params.search.cancel;
        RandomBaselineResult found = random_baseline(points, rp);
        stats.search.num_points = points.size();
        stats.stopped_early = found.stopped_early;
        stats.first_grasp_s = found.first_grasp_s;
        stats.search_s = found.search_s;
        stats.random_tests = found.tests;
        stats.random_tests_per_s = found.search_s > 0 ? found.tests / found.search_s : 0.0;
        for (const auto& q : found.grasps) candidates.push_back({q, std::nullopt, 0.0});
    }
    stats.num_grasps = candidates.size();
    const bool needs_exact_test = params.method == SearchMethod::kPaper;

    // 2. Exact test and exact ε, for as few grasps as the output needs (see plan_grasps' doc).
    const auto verify_start = Clock::now();
    ForceClosureParams fc;
    fc.half_angle_deg = params.search.half_angle_deg;
    fc.cone_edges = params.verify_cone_edges;
    QualityParams qp;
    qp.half_angle_deg = params.search.half_angle_deg;
    qp.cone_edges = params.quality_cone_edges;
    const std::size_t want = params.output_grasps == 0
                                 ? candidates.size()
                                 : std::min<std::size_t>(params.output_grasps, candidates.size());
    double verify_s = 0.0;

    tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                    : tbb::task_arena::automatic);
    std::vector<double> bound(candidates.size(), 0.0);
    std::vector<std::size_t> order(candidates.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    if (want < candidates.size()) {
        arena.execute([&] {
            tbb::parallel_for(std::size_t{0}, candidates.size(), [&](std::size_t i) {
                const auto& q = candidates[i].indices;
                bound[i] = epsilon_upper_bound(gather(points.positions, q),
                                               gather(points.normals, q), result.frame, qp);
            });
            tbb::parallel_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
                if (bound[a] != bound[b]) return bound[a] > bound[b];
                return candidates[a].indices < candidates[b].indices;
            });
        });
    }

    std::vector<PlannedGrasp> kept;
    std::vector<double> best;  // ε of kept grasps, for the stopping threshold
    const std::size_t batch = std::max<std::size_t>(256, want / 4);
    std::vector<char> passed;
    // The exact ε is computed for at most this many grasps; beyond it the bound's order stands.
    const std::size_t cap = want == candidates.size()
                                ? candidates.size()
                                : std::min(candidates.size(), std::max(2 * want, want + 100));
    stats.ranking_exact = true;
    for (std::size_t begin = 0; begin < order.size();) {
        if (begin >= cap) {
            stats.ranking_exact = false;
            break;
        }
        if (kept.size() >= want && want > 0) {
            std::nth_element(best.begin(), best.begin() + (want - 1), best.end(),
                             std::greater<double>());
            if (bound[order[begin]] < best[want - 1]) break;
        }
        const std::size_t end = std::min(cap, begin + batch);
        passed.assign(end - begin, 1);
        const auto t0 = Clock::now();
        arena.execute([&] {
            tbb::parallel_for(begin, end, [&](std::size_t k) {
                PlannedGrasp& g = candidates[order[k]];
                const auto x = gather(points.positions, g.indices);
                const auto n = gather(points.normals, g.indices);
                if (needs_exact_test && !test_force_closure(x, n, result.frame, fc).force_closure) {
                    passed[k - begin] = 0;
                    return;
                }
                g.epsilon = ferrari_canny_epsilon(x, n, result.frame, qp);
            });
        });
        verify_s += seconds_since(t0);
        for (std::size_t k = begin; k < end; ++k) {
            if (needs_exact_test) ++stats.verified;
            if (!passed[k - begin]) {
                ++stats.failed_verification;
                continue;
            }
            kept.push_back(candidates[order[k]]);
            best.push_back(kept.back().epsilon);
        }
        begin = end;
    }
    std::sort(kept.begin(), kept.end(), better);
    if (kept.size() > want) kept.resize(want);
    result.grasps = std::move(kept);
    stats.verify_s = verify_s;
    stats.rank_s = seconds_since(verify_start) - verify_s;
    stats.total_s = seconds_since(start);
    return result;
}

}  // namespace fcgrasp
