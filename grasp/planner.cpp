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
#include <unordered_map>

#include "grasp/concurrency.hpp"
#include "grasp/error.hpp"
#include "grasp/numeric.hpp"
#include "grasp/quality.hpp"
#include "grasp/random_baseline.hpp"
#include "grasp/ranking.hpp"
#include "grasp/refine.hpp"
#include "grasp/set_bound.hpp"
#include "grasp/streaming.hpp"
#include "grasp/wrenches.hpp"

namespace fcgrasp {

using detail::better;
using detail::cancelled;
using detail::Clock;
using detail::gather;
using detail::HandFilter;
using detail::seconds_since;
using detail::StopRule;

double auto_time_budget_s(std::size_t points) { return points <= 2000 ? 0.0 : 20.0; }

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

/// The random sampler's parameters shared by the random method and refinement's random seeds:
/// the plan's cone, threads and Ctrl-C.
RandomBaselineParams random_params(const PlanParams& params) {
    RandomBaselineParams rp;
    rp.half_angle_deg = params.search.half_angle_deg;
    rp.seed = params.search.seed;
    rp.threads = params.search.threads;
    rp.cone_edges = params.cone_edges;
    rp.cancel = params.search.cancel;
    return rp;
}

/// The collecting search: every grasp of the paper's search whose certificate re-checks, or every
/// force-closure 4-set of the random method, into `candidates`.
void collect(const SurfacePoints& points, const PlanParams& params, const SearchParams& search,
             double cos_theta, PlanStats& stats, std::vector<PlannedGrasp>& candidates) {
    if (params.method == SearchMethod::kPaper) {
        SearchResult found = fc_grasp_search(points, search);
        stats.search = found.stats;
        stats.stopped_early = found.stats.stopped_early;
        stats.first_grasp_s = found.stats.first_grasp_s;
        stats.search_s = found.stats.search_s;
        if (cancelled(params)) return;  // Ctrl-C: the caller discards the result
        std::vector<char> ok(found.grasps.size());
        tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                        : tbb::task_arena::automatic);
        arena.execute([&] {
            tbb::parallel_for(std::size_t{0}, found.grasps.size(), [&](std::size_t i) {
                if ((i & 4095) == 0 && cancelled(params)) return;  // Ctrl-C within a second
                ok[i] = check_certificate(points, found.grasps[i].indices,
                                          found.grasps[i].certificate, cos_theta);
            });
        });
        if (cancelled(params)) return;
        candidates.reserve(found.grasps.size());
        for (std::size_t i = 0; i < found.grasps.size(); ++i) {
            if (!ok[i]) {
                ++stats.failed_certificate;
                continue;
            }
            PlannedGrasp g;
            g.indices = found.grasps[i].indices;
            g.certificate = found.grasps[i].certificate;
            candidates.push_back(std::move(g));
        }
    } else {
        RandomBaselineParams rp = random_params(params);
        rp.time_budget_s = search.time_budget_s;
        rp.max_tests = params.max_tests;
        rp.max_grasps = params.search.max_grasps;
        RandomBaselineResult found = random_baseline(points, rp);
        stats.search.num_points = points.size();
        stats.stopped_early = found.stopped_early;
        stats.first_grasp_s = found.first_grasp_s;
        stats.search_s = found.search_s;
        stats.random_tests = found.tests;
        stats.random_tests_per_s = found.search_s > 0 ? found.tests / found.search_s : 0.0;
        for (const auto& q : found.grasps) {
            PlannedGrasp g;
            g.indices = q;
            g.origin = GraspOrigin::kRandom;
            candidates.push_back(std::move(g));
        }
    }
}

/// Refinement's second seeds: the best `refine_seeds` of the force-closure 4-sets among
/// `refine_random_tests_per_point` × points random ones (the random baseline's sampler, its own
/// stream), by exact ε, kept by the hand filter and none of them in `known` (ascending).
std::vector<PlannedGrasp> random_seeds(const SurfacePoints& points, const WrenchFrame& frame,
                                       const PlanParams& params, const StopRule& stop,
                                       const HandFilter& filter,
                                       const std::vector<ContactIndices>& known, PlanStats& stats) {
    const auto tests = static_cast<std::uint64_t>(
        std::llround(params.refine.random_tests_per_point * static_cast<double>(points.size())));
    if (params.method != SearchMethod::kPaper || tests == 0 || stop()) return {};
    const auto start = Clock::now();  // refinement's time (refine_s) includes this
    RandomBaselineParams rp = random_params(params);
    rp.seed = detail::splitmix64(params.search.seed ^ 0x5EEDF0E5EED5ull);  // a stream of its own
    rp.max_tests = tests;
    if (stop.timed)
        rp.time_budget_s =
            std::max(1e-3, std::chrono::duration<double>(stop.deadline - Clock::now()).count());
    const RandomBaselineResult found = random_baseline(points, rp);
    stats.refine.random_tests = found.tests;
    std::vector<PlannedGrasp> all(found.grasps.size());
    const QualityParams quality{params.search.half_angle_deg, params.cone_edges};
    tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                    : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, all.size(), [&](std::size_t i) {
            if ((i & 1023) == 0 && cancelled(params)) return;
            PlannedGrasp& g = all[i];
            g.indices = found.grasps[i];
            g.origin = GraspOrigin::kRandom;
            if (std::binary_search(known.begin(), known.end(), g.indices) ||
                filter(g.indices) != HandFilter::kKept)
                return;  // ε stays 0: not a seed
            g.weight = filter.weight(g.indices);
            g.reachable = filter.reachability(g.indices);
            g.epsilon = ferrari_canny_epsilon(gather(points.positions, g.indices),
                                              gather(points.normals, g.indices), frame, quality);
        });
    });
    std::sort(all.begin(), all.end(), better);
    std::size_t count = 0;
    while (count < all.size() && count < static_cast<std::size_t>(params.refine.seeds) &&
           all[count].epsilon > 0.0)
        ++count;
    all.resize(count);
    stats.refine.random_seeds = count;
    stats.refine.refine_s += seconds_since(start);
    return all;
}

/// The refined grasps of `seeds` (ranked, best first), each once.
std::vector<PlannedGrasp> refined_grasps(const SurfacePoints& points, const WrenchFrame& frame,
                                         const PlanParams& params, const StopRule& stop,
                                         const HandFilter& filter,
                                         const std::vector<PlannedGrasp>& grasps,
                                         PlanStats& stats) {
    std::vector<ContactIndices> seeds;
    std::vector<double> seed_eps;
    for (const PlannedGrasp& g : grasps) {
        seeds.push_back(g.indices);
        seed_eps.push_back(g.epsilon);
    }
    const auto allowed = [&](const ContactIndices& q) { return filter(q) == HandFilter::kKept; };
    const std::vector<RefinedGrasp> refined =
        refine_grasps(points, frame, seeds, seed_eps, params.refine, params.search.half_angle_deg,
                      params.cone_edges, params.search.threads, allowed, stop, &stats.refine);
    std::vector<PlannedGrasp> out;
    std::vector<ContactIndices> known;
    for (const RefinedGrasp& r : refined) {
        if (std::find(known.begin(), known.end(), r.indices) != known.end()) continue;
        known.push_back(r.indices);
        PlannedGrasp g;
        g.indices = r.indices;
        g.epsilon = r.epsilon;
        g.weight = filter.weight(r.indices);
        g.origin = GraspOrigin::kRefined;
        g.reachable = filter.reachability(r.indices);
        out.push_back(std::move(g));
    }
    return out;
}

/// The hand's placement of one grasp, counted in stats.hand.
std::shared_ptr<const HandPlacement> check_hand(const SurfacePoints& points,
                                                const PlanParams& params, const PlannedGrasp& g,
                                                PlanStats& stats) {
    const auto t0 = Clock::now();
    auto placement = std::make_shared<const HandPlacement>(
        params.hand_check(gather(points.positions, g.indices), gather(points.normals, g.indices)));
    stats.hand_s += seconds_since(t0);
    ++stats.hand_checked;
    ++stats.hand[placement->cause];
    return placement;
}

/// With require_hand_feasible false: every written grasp's placement, for information.
void place_written(const SurfacePoints& points, const PlanParams& params,
                   std::vector<PlannedGrasp>& grasps, PlanStats& stats) {
    std::vector<double> seconds(grasps.size(), 0.0);
    tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                    : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, grasps.size(), [&](std::size_t i) {
            PlannedGrasp& g = grasps[i];
            if (g.hand || cancelled(params)) return;
            const auto t0 = Clock::now();
            g.hand = std::make_shared<const HandPlacement>(params.hand_check(
                gather(points.positions, g.indices), gather(points.normals, g.indices)));
            seconds[i] = seconds_since(t0);
        });
    });
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        if (!grasps[i].hand || seconds[i] == 0.0) continue;
        ++stats.hand_checked;
        ++stats.hand[grasps[i].hand->cause];
        stats.hand_s += seconds[i];
    }
}

/// Refines the best `refine_seeds` of `grasps` (ranked, best first) and merges the improved ones
/// in: a refined grasp that the list already has is not added twice, and the merged list is the
/// greedy diverse selection again.
void refine_best(const SurfacePoints& points, const WrenchFrame& frame, const PlanParams& params,
                 const StopRule& stop, const HandFilter& filter, std::vector<PlannedGrasp>& grasps,
                 PlanStats& stats) {
    std::vector<PlannedGrasp> merged = std::move(grasps);
    std::vector<ContactIndices> known;
    for (const PlannedGrasp& g : merged) known.push_back(g.indices);
    std::sort(known.begin(), known.end());
    std::vector<PlannedGrasp> seeds(
        merged.begin(),
        merged.begin() + std::min<std::ptrdiff_t>(params.refine.seeds, merged.size()));
    // Random seeds beside the search's best; they are ranked grasps too.
    for (PlannedGrasp& g : random_seeds(points, frame, params, stop, filter, known, stats)) {
        known.insert(std::upper_bound(known.begin(), known.end(), g.indices), g.indices);
        seeds.push_back(g);
        merged.push_back(std::move(g));
    }
    for (PlannedGrasp& g : refined_grasps(points, frame, params, stop, filter, seeds, stats)) {
        if (std::binary_search(known.begin(), known.end(), g.indices)) continue;
        known.insert(std::upper_bound(known.begin(), known.end(), g.indices), g.indices);
        merged.push_back(std::move(g));
        ++stats.refine.added;
    }
    std::sort(merged.begin(), merged.end(), better);
    detail::DiversityIndex diversity(stats.diversity_distance);
    grasps.clear();
    const bool need_hand = params.hand_required();
    for (PlannedGrasp& g : merged) {
        const auto x = gather(points.positions, g.indices);
        if (diversity.similar_to_selected(x)) {
            ++stats.removed_diversity;
            continue;
        }
        // Refined and random grasps did not pass the ranking's hand level: diversity holds
        // among feasible grasps only, so the hand is asked before the grasp is taken.
        if (need_hand && !g.hand) {
            if (params.max_hand_checks > 0 && stats.hand_checked >= params.max_hand_checks) {
                stats.hand_limit_reached = true;
                stats.ranking_exact = false;
                continue;
            }
            g.hand = check_hand(points, params, g, stats);
            if (!g.hand->feasible()) continue;
        }
        diversity.add(x);
        grasps.push_back(std::move(g));
    }
}

/// Forces of the exact test's equilibrium and the concurrency point of every written grasp.
std::vector<GraspDescription> describe_grasps(const SurfacePoints& points, const PlanParams& params,
                                              const std::vector<PlannedGrasp>& grasps) {
    std::vector<GraspDescription> out(grasps.size());
    const WrenchFrame frame = WrenchFrame::of(points);
    ForceClosureParams fc;
    fc.half_angle_deg = params.search.half_angle_deg;
    fc.cone_edges = params.cone_edges;
    tbb::task_arena arena(params.search.threads > 0 ? params.search.threads
                                                    : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, grasps.size(), [&](std::size_t i) {
            const PlannedGrasp& g = grasps[i];
            const auto x = gather(points.positions, g.indices);
            const auto n = gather(points.normals, g.indices);
            out[i].forces = test_force_closure(x, n, frame, fc).forces;
            if (g.certificate &&
                is_concurrency_point(x, n, fc.half_angle_deg, fc.cone_edges, g.certificate->point))
                out[i].concurrency = g.certificate->point;
            else
                out[i].concurrency = concurrency_point(x, n, fc.half_angle_deg, fc.cone_edges);
        });
    });
    return out;
}

}  // namespace

const char* to_string(GraspOrigin origin) {
    switch (origin) {
        case GraspOrigin::kSearch:
            return "search";
        case GraspOrigin::kRandom:
            return "random";
        default:
            return "refined";
    }
}

const char* to_string(PlanParams::Stream stream) {
    switch (stream) {
        case PlanParams::Stream::kAlways:
            return "true";
        case PlanParams::Stream::kNever:
            return "false";
        default:
            return "auto";
    }
}

PlanParams::Stream parse_stream(const std::string& value) {
    if (value == "auto") return PlanParams::Stream::kAuto;
    if (value == "true") return PlanParams::Stream::kAlways;
    if (value == "false") return PlanParams::Stream::kNever;
    throw InputError("stream", "'" + value + "' is not a choice; use auto, true or false");
}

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
    if (min_observed_contacts < 0 || min_observed_contacts > 4)
        throw InputError("grasp.min_observed_contacts",
                         "= " + std::to_string(min_observed_contacts) + " must be in 0..4");
    if (!(max_surface_variation >= 0.0 && max_surface_variation <= 1.0 / 3.0))
        throw InputError("grasp.max_surface_variation",
                         "= " + std::to_string(max_surface_variation) +
                             " must be in [0, 1/3] (0 = off; a plane has 0, an edge about 0.05 "
                             "to 0.1)");
    if (!(inferred_weight > 0.0 && inferred_weight <= 1.0))
        throw InputError(
            "grasp.inferred_weight",
            "= " + std::to_string(inferred_weight) +
                " must be in (0, 1] (1 = rank by ε alone, ignoring inferred contacts)");
    if (!(min_orientation_confidence >= 0.0 && min_orientation_confidence <= 1.0))
        throw InputError(
            "grasp.min_orientation_confidence",
            "= " + std::to_string(min_orientation_confidence) + " must be in [0, 1] (0 = off)");
}

double edge_limit(double max_surface_variation, std::vector<float> variation) {
    if (!(max_surface_variation > 0.0) || variation.empty()) return max_surface_variation;
    const auto middle = variation.begin() + static_cast<std::ptrdiff_t>(variation.size() / 2);
    std::nth_element(variation.begin(), middle, variation.end());
    return std::min(1.0 / 3.0, std::max(max_surface_variation, HandParams::kNoiseFloorFactor *
                                                                   static_cast<double>(*middle)));
}

bool similar_grasps(const std::array<Eigen::Vector3d, 4>& a,
                    const std::array<Eigen::Vector3d, 4>& b, double distance, int pairs) {
    const double d2 = distance * distance;
    std::array<std::array<bool, 4>, 4> near{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) near[i][j] = (a[i] - b[j]).squaredNorm() <= d2;
    // The largest one-to-one pairing of near contacts, over the 24 pairings.
    std::array<int, 4> p = {0, 1, 2, 3};
    int most = 0;
    do {
        int m = 0;
        for (int i = 0; i < 4; ++i) m += near[i][p[i]];
        most = std::max(most, m);
    } while (most < pairs && std::next_permutation(p.begin(), p.end()));
    return most >= pairs;
}

void PlanParams::validate() const {
    search.validate();
    hand.validate();
    refine.validate();
    if (max_candidates < 1000)
        throw InputError("max_candidates",
                         "= " + std::to_string(max_candidates) + " must be >= 1000");
    if (cone_edges < 16 || cone_edges > 64)
        throw InputError("cone_edges", "= " + std::to_string(cone_edges) +
                                           " must be in 16..64 (edges of the inscribed cones)");
    if (method == SearchMethod::kRandom && search.time_budget_s == 0.0 && max_tests == 0)
        throw InputError("method", "random needs a time budget or a maximum number of tests");
}

PlanResult plan_grasps(const SurfacePoints& points, const PlanParams& params,
                       const std::vector<std::uint8_t>& reachable,
                       const std::vector<std::uint8_t>& point_flags) {
    // Every time of the run counts from here (the time budget, and stats.first_grasp_s).
    const auto start = Clock::now();
    params.validate();
    if (!point_flags.empty() && point_flags.size() != points.size())
        throw InputError("point_flags", "has " + std::to_string(point_flags.size()) +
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
    // The certificate's own cone (inside the inscribed cones of the exact test).
    const double cos_theta = certificate_cos_half_angle(params.search.half_angle_deg,
                                                        params.search.certificate_cone_edges);

    // The hand's filters, with their automatic distances resolved.
    const HandParams& hand = params.hand;
    const double diagonal = points_diagonal(points);
    stats.finger_length = hand.finger_length > 0 ? hand.finger_length : 0.5 * diagonal;
    stats.diversity_distance =
        hand.diversity ? (hand.diversity_distance > 0 ? hand.diversity_distance : 0.05 * diagonal)
                       : 0.0;
    const HandFilter filter(points, hand, reachable, point_flags);

    StopRule stop{params, start, false};
    SearchParams search = params.search;
    search.timed_from = start;
    if (params.auto_time_budget && search.time_budget_s == 0.0)
        search.time_budget_s = auto_time_budget_s(points.size());
    const bool streaming = params.method == SearchMethod::kPaper && params.output_grasps > 0 &&
                           params.search.max_grasps == 0 &&
                           (params.stream == PlanParams::Stream::kAlways ||
                            (params.stream == PlanParams::Stream::kAuto &&
                             (params.prune || search.time_budget_s > 0.0 ||
                              points.size() > PlanParams::kStreamAbovePoints)));
    stats.time_budget_s = search.time_budget_s;
    if (search.time_budget_s > 0.0) {
        stop.timed = true;
        stop.deadline = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(search.time_budget_s));
        search.time_budget_s *= streaming ? detail::kStreamingSearchShare : detail::kSearchShare;
    }
    stats.streamed = streaming;
    std::vector<PlannedGrasp> candidates;
    detail::Ranker ranker(points, result.frame, params, stop, candidates, stats);
    const auto interrupted = [&] {
        stats.stopped_early = "interrupted";
        stats.total_s = seconds_since(start);
        return result;  // Ctrl-C: the caller discards the result, so stop now
    };

    std::size_t want = 0;
    if (streaming) {
        // 1-3. Search, certificates, filters and first bounds together, best cells first; only
        // candidates whose bound can still reach the output stay.
        want = params.output_grasps;
        detail::StreamingPool pool(points, params, result.frame, filter, ranker, candidates, stats,
                                   cos_theta, want);
        StreamingSearch streaming_search(points, search);
        std::optional<SetBound> set_bound;
        if (params.prune) {
            std::vector<std::uint8_t> usable(points.size()), observed(points.size());
            for (std::uint32_t i = 0; i < points.size(); ++i) {
                usable[i] = filter.point_usable(i);
                observed[i] = filter.point_observed(i);
            }
            set_bound.emplace(points, result.frame, params.search.half_angle_deg, std::move(usable),
                              std::move(observed), hand.inferred_weight,
                              hand.min_observed_contacts);
            streaming_search.set_bound(&*set_bound);
        }
        if (search.time_budget_s > 0.0)
            pool.set_deadline(start + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(search.time_budget_s)));
        ranker.set_in_search(true);  // its tightenings run inside the search's workers
        const SearchStats found = streaming_search.run(pool);
        ranker.set_in_search(false);
        pool.end_pass();
        if (cancelled(params)) return interrupted();
        // Visit again the items that removed a grasp which could still be written, until none
        // is left (StreamingPool::unsettled_items): this makes the streamed top N exact.
        const auto settle = [&] {
            std::vector<std::uint32_t> unsettled;
            for (double phi; (phi = pool.unsettled_items(unsettled)), !unsettled.empty();) {
                if (stop()) {
                    stats.ranking_exact = false;
                    return;
                }
                ++stats.ranking_revisits;
                stats.ranking_revisited_items += unsettled.size();
                const double left =
                    stop.timed
                        ? std::max(
                              1e-3,
                              std::chrono::duration<double>(stop.deadline - Clock::now()).count())
                        : 0.0;
                pool.begin_revisit(phi, unsettled);
                const SearchStats revisit = streaming_search.revisit(unsettled, pool, left);
                pool.end_pass();
                if (!revisit.stopped_early.empty()) {
                    stats.ranking_exact = false;
                    return;
                }
            }
        };
        // With a budget, a cheap estimate of the selection first, so that refinement gets its
        // seeds however long the exact check takes; then the check, once, at the end.
        if (stop.timed)
            pool.estimate_selection();
        else
            settle();
        // 4. Refinement past concurrency: the selection's contacts moved while ε grows; the moved
        // grasps join the candidates, so the final selection is the greedy one of both.
        // As the collecting plan: no refinement (nor random seeds) when the search found nothing,
        // so that an input with no concurrent grasp gets its reason.
        if (params.refine.enabled && !stop() && !pool.selection().empty()) {
            std::vector<PlannedGrasp> seeds = pool.selection();
            if (seeds.size() > static_cast<std::size_t>(params.refine.seeds))
                seeds.resize(static_cast<std::size_t>(params.refine.seeds));
            std::vector<ContactIndices> known;
            for (const PlannedGrasp& g : seeds) known.push_back(g.indices);
            std::sort(known.begin(), known.end());
            // Random seeds beside the selection; they join the pool as ranked grasps.
            for (PlannedGrasp& g :
                 random_seeds(points, result.frame, params, stop, filter, known, stats)) {
                seeds.push_back(g);
                pool.add_refined(std::move(g));
            }
            for (PlannedGrasp& g :
                 refined_grasps(points, result.frame, params, stop, filter, seeds, stats))
                if (pool.add_refined(std::move(g))) ++stats.refine.added;
            settle();
        } else if (stop.timed) {
            settle();
        }
        pool.finish();
        const std::uint64_t distinct = stats.search.num_grasps;
        stats.search = found;
        stats.search.num_grasps = distinct;
        stats.stopped_early = found.stopped_early;
        stats.first_grasp_s = found.first_grasp_s;
        stats.search_s = found.search_s;
        if (cancelled(params)) return interrupted();
    } else {
        // 1. Search, and the certificate of every grasp the paper's search returns.
        collect(points, params, search, cos_theta, stats, candidates);
        if (cancelled(params)) return interrupted();
        stats.num_grasps = candidates.size();

        // 2. The hand's hard filters (issue 4), before ranking so that they never empty a full
        // list.
        std::size_t write = 0;  // compacted in place: no second copy of millions of grasps
        for (std::size_t read = 0; read < candidates.size(); ++read) {
            PlannedGrasp& g = candidates[read];
            const HandFilter::Verdict verdict = filter(g.indices);
            if (verdict != HandFilter::kKept) {
                stats.*HandFilter::counter(verdict) += 1;
                continue;
            }
            g.reachable = filter.reachability(g.indices);
            g.weight = filter.weight(g.indices);
            if (write != read) candidates[write] = std::move(g);
            ++write;
        }
        candidates.resize(write);
        stats.num_output_candidates = candidates.size();
        want = params.output_grasps == 0
                   ? candidates.size()
                   : std::min<std::size_t>(params.output_grasps, candidates.size());
    }

    // 3. The exact top N by ε (see plan_grasps' doc): bounds refined lazily, best first.
    const auto rank_start = Clock::now();
    const double verify_before = stats.verify_s;
    std::vector<PlannedGrasp>& grasps = result.grasps;
    bool ranked = want == 0 || ranker.fill(grasps, want);
    if (!ranked && streaming && !cancelled(params)) {
        // Out of time: what is known beats nothing (ranking_exact says it is not the exact top).
        ranker.fill_known(grasps, want);
        ranked = true;
    }
    stats.rank_s = seconds_since(rank_start) - (stats.verify_s - verify_before);

    // 4. Refinement past concurrency: the best grasps' contacts moved while ε grows; the moved
    // grasps join the ranked ones, diversity is applied again, and the ranking fills the slots
    // diversity freed.
    if (!streaming && ranked && params.refine.enabled && !grasps.empty()) {
        refine_best(points, result.frame, params, stop, filter, grasps, stats);
        // Refined grasps pushed the last out of a top N; "all" keeps every grasp.
        if (params.output_grasps > 0 && grasps.size() > want) grasps.resize(want);
        if (!stop()) ranker.fill(grasps, want);
        std::sort(grasps.begin(), grasps.end(), better);
    }
    if (cancelled(params)) stats.stopped_early = "interrupted";
    if (stop() && stats.stopped_early.empty()) stats.stopped_early = stop.reason();

    if (params.hand_check && !params.hand_required() && !cancelled(params))
        place_written(points, params, grasps, stats);
    if (stats.hand_limit_reached && stats.stopped_early.empty()) stats.stopped_early = "hand_limit";
    stats.top_n_proven = stats.ranking_exact && stats.stopped_early.empty() &&
                         stats.search.samples_capped == 0 && params.method == SearchMethod::kPaper;
    // 5. What each written grasp is: its equilibrium forces and, if it has one, a concurrency
    // point (the certificate's when it holds for the inscribed cones).
    result.descriptions = describe_grasps(points, params, grasps);
    stats.total_s = seconds_since(start);
    return result;
}

}  // namespace fcgrasp
