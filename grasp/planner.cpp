#include "grasp/planner.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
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

}  // namespace

double points_diagonal(const SurfacePoints& points) {
    if (points.size() == 0) return 0.0;
    Eigen::Vector3d lo = points.positions[0], hi = lo;
    for (const auto& p : points.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return (hi - lo).norm();
}

namespace {

bool cancelled(const PlanParams& params) {
    return params.search.cancel != nullptr && params.search.cancel->load();
}

bool better(const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.epsilon != b.epsilon) return a.epsilon > b.epsilon;
    return a.indices < b.indices;
}

/// Diversity (issue 4): the greedy selection, in the order of `sorted` (best first), of up to
/// `want` grasps (0 = all) none of which is similar_grasps() to a better selected one; returns
/// their positions in `sorted` and counts the skipped ones in *skipped. Selected grasps are
/// indexed by the grid cells (side d) of their four contacts: a similar grasp has a contact
/// within d of this grasp's first contact, so the 27 cells around that contact hold it.
std::vector<std::size_t> diverse_prefix(const std::vector<PlannedGrasp>& sorted,
                                        const SurfacePoints& points, double d, std::size_t want,
                                        std::uint64_t* skipped) {
    const auto cell = [d](const Eigen::Vector3d& p) {
        return std::array<std::int64_t, 3>{static_cast<std::int64_t>(std::floor(p.x() / d)),
                                           static_cast<std::int64_t>(std::floor(p.y() / d)),
                                           static_cast<std::int64_t>(std::floor(p.z() / d))};
    };
    std::map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>> grid;
    std::vector<std::size_t> pick;
    std::vector<std::array<Eigen::Vector3d, 4>> taken;
    std::uint64_t skips = 0;
    for (std::size_t s = 0; s < sorted.size(); ++s) {
        if (want > 0 && pick.size() >= want) break;
        const auto x = gather(points.positions, sorted[s].indices);
        const auto c = cell(x[0]);
        bool close = false;
        for (std::int64_t i = -1; i <= 1 && !close; ++i)
            for (std::int64_t j = -1; j <= 1 && !close; ++j)
                for (std::int64_t k = -1; k <= 1 && !close; ++k) {
                    const auto it = grid.find({c[0] + i, c[1] + j, c[2] + k});
                    if (it == grid.end()) continue;
                    for (const std::uint32_t t : it->second)
                        if (similar_grasps(x, taken[t], d)) {
                            close = true;
                            break;
                        }
                }
        if (close) {
            ++skips;
            continue;
        }
        const auto id = static_cast<std::uint32_t>(taken.size());
        taken.push_back(x);
        std::array<std::array<std::int64_t, 3>, 4> cells{};
        for (int f = 0; f < 4; ++f) {
            cells[f] = cell(x[f]);
            if (std::find(cells.begin(), cells.begin() + f, cells[f]) == cells.begin() + f)
                grid[cells[f]].push_back(id);
        }
        pick.push_back(s);
    }
    if (skipped) *skipped = skips;
    return pick;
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

void HandParams::validate() const {
    const auto non_negative = [](double v, const char* key) {
        if (!(v >= 0.0) || !std::isfinite(v))
            throw InputError(std::string("grasp.") + key,
                             "= " + std::to_string(v) + " must be a distance >= 0 (metres)");
    };
    non_negative(min_contact_separation, "min_contact_separation");
    non_negative(max_span, "max_span");
    non_negative(finger_length, "finger_length");
    non_negative(diversity_distance, "diversity_distance");
    if (max_span > 0.0 && min_contact_separation >= max_span)
        throw InputError("grasp.max_span", "= " + std::to_string(max_span) +
                                               " must be larger than min_contact_separation");
}

bool similar_grasps(const std::array<Eigen::Vector3d, 4>& a,
                    const std::array<Eigen::Vector3d, 4>& b, double distance) {
    const double d2 = distance * distance;
    const auto covered = [d2](const std::array<Eigen::Vector3d, 4>& x,
                              const std::array<Eigen::Vector3d, 4>& y) {
        for (const auto& p : x) {
            bool near = false;
            for (const auto& q : y) near = near || (p - q).squaredNorm() <= d2;
            if (!near) return false;
        }
        return true;
    };
    return covered(a, b) && covered(b, a);
}

void PlanParams::validate() const {
    search.validate();
    hand.validate();
    if (verify_cone_edges < 16)
        throw InputError("verify_cone_edges",
                         "= " + std::to_string(verify_cone_edges) + " must be >= 16");
    if (quality_cone_edges < 3)
        throw InputError("quality_cone_edges",
                         "= " + std::to_string(quality_cone_edges) + " must be >= 3");
    if (method == SearchMethod::kRandom && search.time_budget_s == 0.0 && max_tests == 0)
        throw InputError("method", "random needs a time budget or a maximum number of tests");
}

PlanResult plan_grasps(const SurfacePoints& points, const PlanParams& params,
                       const std::vector<std::uint8_t>& reachable,
                       const std::vector<std::uint8_t>& facing_sensor) {
    params.validate();
    if (!facing_sensor.empty() && facing_sensor.size() != points.size())
        throw InputError("facing_sensor", "has " + std::to_string(facing_sensor.size()) +
                                              " entries for " + std::to_string(points.size()) +
                                              " points; expected one per point");
    if (!reachable.empty() && reachable.size() != points.size())
        throw InputError("reachable", "has " + std::to_string(reachable.size()) + " entries for " +
                                          std::to_string(points.size()) + " points");
    if (params.hand.require_reachable && reachable.empty())
        throw InputError("grasp.require_reachable",
                         "needs the object's surface to cast finger rays against; it is "
                         "available in `fcgrasp run`, not for a bare point file");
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
        if (cancelled(params)) {  // Ctrl-C: the caller discards the result, so stop now
            stats.num_grasps = found.grasps.size();
            stats.stopped_early = "interrupted";
            stats.total_s = seconds_since(start);
            return result;
        }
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
            candidates.push_back(
                {found.grasps[i].indices, found.grasps[i].certificate, 0.0, std::nullopt});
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
        for (const auto& q : found.grasps)
            candidates.push_back({q, std::nullopt, 0.0, std::nullopt});
    }
    stats.num_grasps = candidates.size();

    // 2. The hand's hard filters (issue 4), before ranking so that they never empty a full list.
    const HandParams& hand = params.hand;
    const double diagonal = points_diagonal(points);
    stats.finger_length = hand.finger_length > 0 ? hand.finger_length : 0.5 * diagonal;
    stats.diversity_distance =
        hand.diversity ? (hand.diversity_distance > 0 ? hand.diversity_distance : 0.05 * diagonal)
                       : 0.0;
    {
        const double sep2 = hand.min_contact_separation * hand.min_contact_separation;
        const double span2 = hand.max_span * hand.max_span;
        std::size_t write = 0;  // compacted in place: no second copy of millions of grasps
        for (std::size_t read = 0; read < candidates.size(); ++read) {
            PlannedGrasp& g = candidates[read];
            if (!facing_sensor.empty() &&
                (facing_sensor[g.indices[0]] || facing_sensor[g.indices[1]] ||
                 facing_sensor[g.indices[2]] || facing_sensor[g.indices[3]])) {
                ++stats.removed_facing_sensor;
                continue;
            }
            const auto x = gather(points.positions, g.indices);
            double closest = std::numeric_limits<double>::infinity(), farthest = 0.0;
            for (int a = 0; a < 4; ++a)
                for (int b = a + 1; b < 4; ++b) {
                    const double d2 = (x[a] - x[b]).squaredNorm();
                    closest = std::min(closest, d2);
                    farthest = std::max(farthest, d2);
                }
            if (sep2 > 0 && closest < sep2) {
                ++stats.removed_min_contact_separation;
                continue;
            }
            if (span2 > 0 && farthest > span2) {
                ++stats.removed_max_span;
                continue;
            }
            if (!reachable.empty()) {
                std::array<bool, 4> r{};
                for (int f = 0; f < 4; ++f) r[f] = reachable[g.indices[f]] != 0;
                g.reachable = r;
                if (hand.require_reachable && !(r[0] && r[1] && r[2] && r[3])) {
                    ++stats.removed_unreachable;
                    continue;
                }
            }
            if (write != read) candidates[write] = std::move(g);
            ++write;
        }
        candidates.resize(write);
    }
    stats.num_output_candidates = candidates.size();
    const bool needs_exact_test = params.method == SearchMethod::kPaper;

    // 3. Exact test and exact ε, for as few grasps as the output needs (see plan_grasps' doc).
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
    const std::size_t batch = std::max<std::size_t>(64, want / 2);
    std::vector<char> passed;
    // The exact ε is computed for at most this many grasps; beyond it the bound's order stands.
    // Diversity skips near-duplicates of better grasps, so it needs more candidates ranked.
    const bool diverse = stats.diversity_distance > 0.0;
    const std::size_t cap =
        want == candidates.size()
            ? candidates.size()
            : std::min(candidates.size(),
                       diverse ? std::max(4 * want, want + 300) : std::max(2 * want, want + 100));
    stats.ranking_exact = true;
    for (std::size_t begin = 0; begin < order.size();) {
        if (cancelled(params)) {
            stats.stopped_early = "interrupted";
            break;
        }
        if (begin >= cap) {
            stats.ranking_exact = false;
            break;
        }
        // Stop once no unranked grasp can enter the output: its ε <= bound < the ε of the
        // want-th output grasp (with diversity: of the want-th diverse pick in ε order, which a
        // worse grasp cannot change).
        if (kept.size() >= want && want > 0) {
            double threshold = -1.0;
            if (diverse) {
                std::sort(kept.begin(), kept.end(), better);
                const auto pick =
                    diverse_prefix(kept, points, stats.diversity_distance, want, nullptr);
                if (pick.size() >= want) threshold = kept[pick.back()].epsilon;
            } else {
                std::nth_element(best.begin(), best.begin() + (want - 1), best.end(),
                                 std::greater<double>());
                threshold = best[want - 1];
            }
            if (bound[order[begin]] < threshold) break;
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
    if (stats.diversity_distance > 0.0) {
        std::vector<std::size_t> pick =
            diverse_prefix(kept, points, stats.diversity_distance, want, &stats.removed_diversity);
        std::vector<PlannedGrasp> selected;
        selected.reserve(pick.size());
        for (const std::size_t i : pick) selected.push_back(std::move(kept[i]));
        kept = std::move(selected);
    }
    if (kept.size() > want) kept.resize(want);
    result.grasps = std::move(kept);
    stats.verify_s = verify_s;
    stats.rank_s = seconds_since(verify_start) - verify_s;
    stats.total_s = seconds_since(start);
    return result;
}

}  // namespace fcgrasp
