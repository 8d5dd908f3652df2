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
#include "grasp/refine.hpp"
#include "grasp/wrenches.hpp"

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

/// When the run must stop: Ctrl-C, or the end of grasp.time_budget_s, which bounds the whole run
/// (search or sampling get kSearchShare of it, ranking and refinement the rest).
struct StopRule {
    const PlanParams& params;
    Clock::time_point deadline;
    bool timed = false;
    bool operator()() const { return cancelled(params) || (timed && Clock::now() >= deadline); }
    const char* reason() const { return cancelled(params) ? "interrupted" : "time_budget"; }
};
constexpr double kSearchShare = 0.75;

/// The selected grasps of the diversity rule, indexed by the grid cells (side d) of their
/// contacts. A grasp similar to a selected one shares three contacts with it up to d, so one of its
/// first two contacts is within d of a contact of that grasp: the 27 cells around each of the two
/// hold every grasp it must be compared with.
class DiversityIndex {
  public:
    explicit DiversityIndex(double d) : d_(d) {}
    bool similar_to_selected(const std::array<Eigen::Vector3d, 4>& x) const {
        if (!(d_ > 0.0)) return false;
        for (int f = 0; f < 2; ++f) {
            const auto c = cell(x[f]);
            for (std::int64_t i = -1; i <= 1; ++i)
                for (std::int64_t j = -1; j <= 1; ++j)
                    for (std::int64_t k = -1; k <= 1; ++k) {
                        const auto it = grid_.find({c[0] + i, c[1] + j, c[2] + k});
                        if (it == grid_.end()) continue;
                        for (const std::uint32_t t : it->second)
                            if (similar_grasps(x, taken_[t], d_)) return true;
                    }
        }
        return false;
    }
    void add(const std::array<Eigen::Vector3d, 4>& x) {
        if (!(d_ > 0.0)) return;
        const auto id = static_cast<std::uint32_t>(taken_.size());
        taken_.push_back(x);
        std::array<std::array<std::int64_t, 3>, 4> cells{};
        for (int f = 0; f < 4; ++f) {
            cells[f] = cell(x[f]);
            if (std::find(cells.begin(), cells.begin() + f, cells[f]) == cells.begin() + f)
                grid_[cells[f]].push_back(id);
        }
    }

  private:
    std::array<std::int64_t, 3> cell(const Eigen::Vector3d& p) const {
        return {static_cast<std::int64_t>(std::floor(p.x() / d_)),
                static_cast<std::int64_t>(std::floor(p.y() / d_)),
                static_cast<std::int64_t>(std::floor(p.z() / d_))};
    }
    double d_;
    struct CellHash {
        std::size_t operator()(const std::array<std::int64_t, 3>& c) const {
            const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v); };
            return static_cast<std::size_t>(detail::splitmix64(
                u(c[0]) ^ detail::splitmix64(u(c[1]) ^ detail::splitmix64(u(c[2])))));
        }
    };
    std::unordered_map<std::array<std::int64_t, 3>, std::vector<std::uint32_t>, CellHash> grid_;
    std::vector<std::array<Eigen::Vector3d, 4>> taken_;
};

/// The exact ranking. Every candidate sits in a max-heap keyed by an upper bound of its ε, at one
/// of four levels of cost and tightness: the circular cones' support in directions of the grasp
/// (~1 µs), the same after 10 descent steps (~3 µs), the exact ε of circumscribed 4-edge cones
/// (~20 µs), the exact test and exact ε (~0.1 ms). The top entry is refined to its next level and
/// pushed back; when the top entry is an exact ε, no other candidate can beat it (their ε <= their
/// bound <= it), so it is final: grasps leave the heap in exact ε order. A final grasp similar to a
/// selected one is skipped (diversity), and a candidate similar to a selected one is dropped before
/// it costs anything more, since the selected grasp is better. The top entries are refined in
/// batches of a fixed size, in parallel; the batch size does not depend on the thread count, so
/// neither do the results.
class Ranker {
    enum Level : std::uint8_t {
        kSupport = 0,
        kDescent = 1,
        kCircumscribed = 2,
        kExact = 3,
        kDropped = 4
    };
    struct Entry {
        double value;  // an upper bound of ε, or ε itself at kExact
        Level level;
        std::uint32_t candidate;
    };
    static constexpr std::size_t kBatch = 256;
    // Descent steps of the second bound: 10 cut the circumscribed bounds of an 800-point torus's
    // ranking from 250,926 (5 steps) to 188,924; 30 and 60 steps cost more than they saved.
    static constexpr int kDescentSteps = 10;

    // Heap order: larger value on top; at equal value an unfinished entry first (its ε may equal
    // the value), then smaller indices, so the final order is by ε, ties by indices.
    struct Order {
        const std::vector<PlannedGrasp>* candidates;
        bool operator()(const Entry& a, const Entry& b) const {
            if (a.value != b.value) return a.value < b.value;
            if ((a.level == kExact) != (b.level == kExact)) return a.level == kExact;
            return (*candidates)[a.candidate].indices > (*candidates)[b.candidate].indices;
        }
    };
    Order order() const { return Order{&candidates_}; }

  public:
    Ranker(const SurfacePoints& points, const WrenchFrame& frame, const PlanParams& params,
           const StopRule& stop, std::vector<PlannedGrasp>& candidates, PlanStats& stats)
        : points_(points),
          frame_(frame),
          params_(params),
          stop_(stop),
          candidates_(candidates),
          stats_(stats),
          arena_(params.search.threads > 0 ? params.search.threads : tbb::task_arena::automatic),
          diversity_(stats.diversity_distance) {
        fc_.half_angle_deg = params.search.half_angle_deg;
        fc_.cone_edges = params.cone_edges;
        qp_.half_angle_deg = params.search.half_angle_deg;
        qp_.cone_edges = params.cone_edges;
    }

    /// Appends to `selected` the next grasps in exact ε order that pass diversity against it,
    /// until it holds `want` or no candidate is left; false if interrupted. May be called again
    /// with more grasps in `selected` (refined ones): diversity then holds against those too.
    bool fill(std::vector<PlannedGrasp>& selected, std::size_t want) {
        if (!started_ && !start(want)) return interrupted();
        diversity_ = DiversityIndex(stats_.diversity_distance);
        for (const PlannedGrasp& g : selected) diversity_.add(gather(points_.positions, g.indices));
        std::vector<Entry> batch;
        while (!heap_.empty() && selected.size() < want) {
            if (stop_()) return interrupted();
            if (heap_.front().level == kExact) {
                std::pop_heap(heap_.begin(), heap_.end(), order());
                const Entry e = heap_.back();
                heap_.pop_back();
                PlannedGrasp& g = candidates_[e.candidate];
                const auto x = gather(points_.positions, g.indices);
                if (diversity_.similar_to_selected(x)) {
                    ++stats_.removed_diversity;
                    continue;
                }
                diversity_.add(x);
                selected.push_back(std::move(g));
                continue;
            }
            batch.clear();
            while (!heap_.empty() && batch.size() < kBatch && heap_.front().level != kExact) {
                std::pop_heap(heap_.begin(), heap_.end(), order());
                const Entry e = heap_.back();
                heap_.pop_back();
                batch.push_back(Entry{e.value, static_cast<Level>(e.level + 1), e.candidate});
            }
            if (!evaluate(batch)) return interrupted();
            for (const Entry& e : batch) {
                if (e.level == kDropped) continue;
                heap_.push_back(e);
                std::push_heap(heap_.begin(), heap_.end(), order());
            }
        }
        return true;
    }

  private:
    // Every candidate's first value, and the heap. Writing every grasp needs every exact ε, so
    // then the bounds are skipped.
    bool start(std::size_t want) {
        started_ = true;
        const Level first = want >= candidates_.size() ? kExact : kSupport;
        heap_.resize(candidates_.size());
        for (std::size_t i = 0; i < heap_.size(); ++i)
            heap_[i] = {0.0, first, static_cast<std::uint32_t>(i)};
        if (!evaluate(heap_)) return false;
        heap_.erase(std::remove_if(heap_.begin(), heap_.end(),
                                   [](const Entry& e) { return e.level == kDropped; }),
                    heap_.end());
        std::make_heap(heap_.begin(), heap_.end(), order());
        return true;
    }

  private:
    // Computes each entry's value at its level, in parallel; false if interrupted.
    bool evaluate(std::vector<Entry>& entries) {
        const bool exact_test = params_.method == SearchMethod::kPaper;
        const auto t0 = Clock::now();
        std::vector<char> failed(entries.size(), 0);
        arena_.execute([&] {
            tbb::parallel_for(std::size_t{0}, entries.size(), [&](std::size_t k) {
                if ((k & 1023) == 0 && stop_()) return;
                Entry& e = entries[k];
                PlannedGrasp& g = candidates_[e.candidate];
                const auto x = gather(points_.positions, g.indices);
                const auto n = gather(points_.normals, g.indices);
                // Similar to a selected (so better) grasp: it can never be selected. The index
                // is only read while the batch is refined.
                if (e.level > kSupport && diversity_.similar_to_selected(x)) {
                    failed[k] = 3;
                    return;
                }
                if (e.level == kSupport) {
                    e.value = epsilon_upper_bound(x, n, frame_, qp_);
                } else if (e.level == kDescent) {
                    e.value =
                        std::min(e.value, epsilon_upper_bound(x, n, frame_, qp_, kDescentSteps));
                } else if (e.level == kCircumscribed) {
                    e.value =
                        std::min(e.value, epsilon_upper_bound_circumscribed(x, n, frame_, qp_, 4));
                } else {
                    if (exact_test && !test_force_closure(x, n, frame_, fc_).force_closure) {
                        failed[k] = 1;
                    } else {
                        g.epsilon = ferrari_canny_epsilon(x, n, frame_, qp_);
                        e.value = g.epsilon;
                        // A ball of zero radius is not a grasp a user can take.
                        if (!(g.epsilon > 0.0)) failed[k] = 2;
                    }
                }
            });
        });
        if (stop_()) return false;
        for (std::size_t k = 0; k < entries.size(); ++k) {
            Entry& e = entries[k];
            if (failed[k] == 3) {
                ++stats_.removed_diversity;
                e.level = kDropped;
                continue;
            }
            if (e.level == kDescent) ++stats_.ranking_descent;
            if (e.level == kCircumscribed) ++stats_.ranking_circumscribed;
            if (e.level != kExact) continue;
            ++stats_.ranking_exact_epsilon;
            if (exact_test) ++stats_.verified;
            if (failed[k] == 1) ++stats_.failed_verification;
            if (failed[k] == 2) ++stats_.zero_epsilon;
            if (failed[k]) e.level = kDropped;
        }
        stats_.verify_s += seconds_since(t0);
        return true;
    }

    bool interrupted() {
        stats_.stopped_early = stop_.reason();
        stats_.ranking_exact = false;
        return false;
    }

    const SurfacePoints& points_;
    const WrenchFrame& frame_;
    const PlanParams& params_;
    const StopRule& stop_;
    std::vector<PlannedGrasp>& candidates_;
    PlanStats& stats_;
    tbb::task_arena arena_;
    DiversityIndex diversity_;
    ForceClosureParams fc_;
    QualityParams qp_;
    std::vector<Entry> heap_;
    bool started_ = false;
};

bool better(const PlannedGrasp& a, const PlannedGrasp& b) {
    if (a.epsilon != b.epsilon) return a.epsilon > b.epsilon;
    return a.indices < b.indices;
}

/// The hand's hard filters (issue 4), for the search's grasps and for refined ones alike.
class HandFilter {
  public:
    enum Verdict { kKept, kFacingSensor, kSeparation, kSpan, kUnreachable };
    HandFilter(const SurfacePoints& points, const HandParams& hand,
               const std::vector<std::uint8_t>& reachable,
               const std::vector<std::uint8_t>& facing_sensor)
        : points_(points),
          hand_(hand),
          reachable_(reachable),
          facing_(facing_sensor),
          sep2_(hand.min_contact_separation * hand.min_contact_separation),
          span2_(hand.max_span * hand.max_span) {}

    /// The first filter the grasp fails, in the order the stats count them.
    Verdict operator()(const ContactIndices& q) const {
        if (!facing_.empty() && (facing_[q[0]] || facing_[q[1]] || facing_[q[2]] || facing_[q[3]]))
            return kFacingSensor;
        const auto x = gather(points_.positions, q);
        double closest = std::numeric_limits<double>::infinity(), farthest = 0.0;
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) {
                const double d2 = (x[a] - x[b]).squaredNorm();
                closest = std::min(closest, d2);
                farthest = std::max(farthest, d2);
            }
        if (sep2_ > 0 && closest < sep2_) return kSeparation;
        if (span2_ > 0 && farthest > span2_) return kSpan;
        if (hand_.require_reachable && !reachable_.empty() &&
            !(reachable_[q[0]] && reachable_[q[1]] && reachable_[q[2]] && reachable_[q[3]]))
            return kUnreachable;
        return kKept;
    }

    std::optional<std::array<bool, 4>> reachability(const ContactIndices& q) const {
        if (reachable_.empty()) return std::nullopt;
        return std::array<bool, 4>{reachable_[q[0]] != 0, reachable_[q[1]] != 0,
                                   reachable_[q[2]] != 0, reachable_[q[3]] != 0};
    }

    /// The PlanStats counter of a filter.
    static std::uint64_t PlanStats::*counter(Verdict v) {
        switch (v) {
            case kFacingSensor:
                return &PlanStats::removed_facing_sensor;
            case kSeparation:
                return &PlanStats::removed_min_contact_separation;
            case kSpan:
                return &PlanStats::removed_max_span;
            default:
                return &PlanStats::removed_unreachable;
        }
    }

  private:
    const SurfacePoints& points_;
    const HandParams& hand_;
    const std::vector<std::uint8_t>& reachable_;
    const std::vector<std::uint8_t>& facing_;
    double sep2_, span2_;
};

/// Refines the best `refine_seeds` of `grasps` (ranked, best first) and merges the improved ones
/// in: a refined grasp that the list or the search already has is not added twice, and the merged
/// list is the greedy diverse selection again.
void refine_best(const SurfacePoints& points, const WrenchFrame& frame, const PlanParams& params,
                 const StopRule& stop, const HandFilter& filter, std::vector<PlannedGrasp>& grasps,
                 PlanStats& stats) {
    const std::size_t count = std::min<std::size_t>(params.refine.seeds, grasps.size());
    std::vector<ContactIndices> seeds;
    std::vector<double> seed_eps;
    for (std::size_t i = 0; i < count; ++i) {
        seeds.push_back(grasps[i].indices);
        seed_eps.push_back(grasps[i].epsilon);
    }
    const auto allowed = [&](const ContactIndices& q) { return filter(q) == HandFilter::kKept; };
    const std::vector<RefinedGrasp> refined =
        refine_grasps(points, frame, seeds, seed_eps, params.refine, params.search.half_angle_deg,
                      params.cone_edges, params.search.threads, allowed, stop, &stats.refine);
    std::vector<PlannedGrasp> merged = std::move(grasps);
    std::vector<ContactIndices> known;
    for (const PlannedGrasp& g : merged) known.push_back(g.indices);
    std::sort(known.begin(), known.end());
    for (const RefinedGrasp& r : refined) {
        if (std::binary_search(known.begin(), known.end(), r.indices)) continue;
        known.insert(std::upper_bound(known.begin(), known.end(), r.indices), r.indices);
        PlannedGrasp g;
        g.indices = r.indices;
        g.epsilon = r.epsilon;
        g.origin = GraspOrigin::kRefined;
        g.reachable = filter.reachability(r.indices);
        merged.push_back(std::move(g));
        ++stats.refine.added;
    }
    std::sort(merged.begin(), merged.end(), better);
    DiversityIndex diversity(stats.diversity_distance);
    grasps.clear();
    for (PlannedGrasp& g : merged) {
        const auto x = gather(points.positions, g.indices);
        if (diversity.similar_to_selected(x)) {
            ++stats.removed_diversity;
            continue;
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
    } while (most < 3 && std::next_permutation(p.begin(), p.end()));
    return most >= 3;
}

void PlanParams::validate() const {
    search.validate();
    hand.validate();
    refine.validate();
    if (cone_edges < 16 || cone_edges > 64)
        throw InputError("cone_edges", "= " + std::to_string(cone_edges) +
                                           " must be in 16..64 (edges of the inscribed cones)");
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
    // The certificate's own cone (inside the inscribed cones of the exact test).
    const double cos_theta = certificate_cos_half_angle(params.search.half_angle_deg,
                                                        params.search.certificate_cone_edges);

    // 1. Search, and the certificate of every grasp the paper's search returns.
    std::vector<PlannedGrasp> candidates;
    StopRule stop{params, start, false};
    SearchParams search = params.search;
    if (search.time_budget_s > 0.0) {
        stop.timed = true;
        stop.deadline = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(search.time_budget_s));
        search.time_budget_s *= kSearchShare;
    }
    if (params.method == SearchMethod::kPaper) {
        SearchResult found = fc_grasp_search(points, search);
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
                if ((i & 4095) == 0 && cancelled(params)) return;  // Ctrl-C within a second
                ok[i] = check_certificate(points, found.grasps[i].indices,
                                          found.grasps[i].certificate, cos_theta);
            });
        });
        if (cancelled(params)) {
            stats.num_grasps = found.grasps.size();
            stats.stopped_early = "interrupted";
            stats.total_s = seconds_since(start);
            return result;
        }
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
        RandomBaselineParams rp;
        rp.half_angle_deg = params.search.half_angle_deg;
        rp.seed = params.search.seed;
        rp.threads = params.search.threads;
        rp.time_budget_s = search.time_budget_s;
        rp.max_tests = params.max_tests;
        rp.max_grasps = params.search.max_grasps;
        rp.cone_edges = params.cone_edges;
        rp.cancel = params.search.cancel;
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
    stats.num_grasps = candidates.size();

    // 2. The hand's hard filters (issue 4), before ranking so that they never empty a full list.
    const HandParams& hand = params.hand;
    const double diagonal = points_diagonal(points);
    stats.finger_length = hand.finger_length > 0 ? hand.finger_length : 0.5 * diagonal;
    stats.diversity_distance =
        hand.diversity ? (hand.diversity_distance > 0 ? hand.diversity_distance : 0.05 * diagonal)
                       : 0.0;
    const HandFilter filter(points, hand, reachable, facing_sensor);
    {
        std::size_t write = 0;  // compacted in place: no second copy of millions of grasps
        for (std::size_t read = 0; read < candidates.size(); ++read) {
            PlannedGrasp& g = candidates[read];
            const HandFilter::Verdict verdict = filter(g.indices);
            if (verdict != HandFilter::kKept) {
                stats.*HandFilter::counter(verdict) += 1;
                continue;
            }
            g.reachable = filter.reachability(g.indices);
            if (write != read) candidates[write] = std::move(g);
            ++write;
        }
        candidates.resize(write);
    }
    stats.num_output_candidates = candidates.size();

    // 3. The exact top N by ε (see plan_grasps' doc): bounds refined lazily, best first.
    const auto rank_start = Clock::now();
    const std::size_t want = params.output_grasps == 0
                                 ? candidates.size()
                                 : std::min<std::size_t>(params.output_grasps, candidates.size());
    Ranker ranker(points, result.frame, params, stop, candidates, stats);
    std::vector<PlannedGrasp>& grasps = result.grasps;
    const bool ranked = want == 0 || ranker.fill(grasps, want);
    stats.rank_s = seconds_since(rank_start) - stats.verify_s;

    // 4. Refinement past concurrency: the best grasps' contacts moved while ε grows; the moved
    // grasps join the ranked ones, diversity is applied again, and the ranking fills the slots
    // diversity freed.
    if (ranked && params.refine.enabled && !grasps.empty()) {
        refine_best(points, result.frame, params, stop, filter, grasps, stats);
        // Refined grasps pushed the last out of a top N; "all" keeps every grasp.
        if (params.output_grasps > 0 && grasps.size() > want) grasps.resize(want);
        if (!stop()) ranker.fill(grasps, want);
        std::sort(grasps.begin(), grasps.end(), better);
    }
    if (cancelled(params)) stats.stopped_early = "interrupted";
    if (stop() && stats.stopped_early.empty()) stats.stopped_early = stop.reason();

    // 5. What each written grasp is: its equilibrium forces and, if it has one, a concurrency
    // point (the certificate's when it holds for the inscribed cones).
    result.descriptions = describe_grasps(points, params, grasps);
    stats.total_s = seconds_since(start);
    return result;
}

}  // namespace fcgrasp
