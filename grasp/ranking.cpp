#include "grasp/ranking.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "grasp/numeric.hpp"

namespace fcgrasp::detail {

// ---- DiversityIndex ----------------------------------------------------------------------------

bool DiversityIndex::similar_to_selected(const std::array<Eigen::Vector3d, 4>& x) const {
    if (!(d_ > 0.0)) return false;
    for (int f = 0; f < 5 - pairs_; ++f) {
        const auto c = cell(x[f]);
        for (std::int64_t i = -1; i <= 1; ++i)
            for (std::int64_t j = -1; j <= 1; ++j)
                for (std::int64_t k = -1; k <= 1; ++k) {
                    const auto it = grid_.find({c[0] + i, c[1] + j, c[2] + k});
                    if (it == grid_.end()) continue;
                    for (const std::uint32_t t : it->second)
                        if (similar_grasps(x, taken_[t], d_, pairs_)) return true;
                }
    }
    return false;
}

void DiversityIndex::add(const std::array<Eigen::Vector3d, 4>& x) {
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

std::array<std::int64_t, 3> DiversityIndex::cell(const Eigen::Vector3d& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x() / d_)),
            static_cast<std::int64_t>(std::floor(p.y() / d_)),
            static_cast<std::int64_t>(std::floor(p.z() / d_))};
}

std::size_t DiversityIndex::CellHash::operator()(const std::array<std::int64_t, 3>& c) const {
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v); };
    return static_cast<std::size_t>(
        splitmix64(u(c[0]) ^ splitmix64(u(c[1]) ^ splitmix64(u(c[2])))));
}

// ---- HandFilter --------------------------------------------------------------------------------

HandFilter::HandFilter(const SurfacePoints& points, const HandParams& hand,
                       const std::vector<std::uint8_t>& reachable,
                       const std::vector<std::uint8_t>& point_flags)
    : points_(points),
      hand_(hand),
      reachable_(reachable),
      flags_(point_flags),
      sep2_(hand.min_contact_separation * hand.min_contact_separation),
      span2_(hand.max_span * hand.max_span) {}

HandFilter::Verdict HandFilter::operator()(const ContactIndices& q) const {
    if (!flags_.empty()) {
        const std::uint8_t any = flags_[q[0]] | flags_[q[1]] | flags_[q[2]] | flags_[q[3]];
        if (any & kPointFacingSensor) return kFacingSensor;
        if (any & kPointDoubtfulOrientation) return kDoubtfulOrientation;
        if (any & kPointInferred) {
            int observed = 0;
            for (int k = 0; k < 4; ++k) observed += (flags_[q[k]] & kPointInferred) ? 0 : 1;
            if (observed < hand_.min_observed_contacts) return kTooFewObserved;
        }
        if (any & kPointOnEdge) return kOnEdge;
    }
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

std::optional<std::array<bool, 4>> HandFilter::reachability(const ContactIndices& q) const {
    if (reachable_.empty()) return std::nullopt;
    return std::array<bool, 4>{reachable_[q[0]] != 0, reachable_[q[1]] != 0, reachable_[q[2]] != 0,
                               reachable_[q[3]] != 0};
}

double HandFilter::weight(const ContactIndices& q) const {
    if (flags_.empty() || hand_.inferred_weight == 1.0) return 1.0;
    double w = 1.0;
    for (const std::uint32_t i : q)
        if (flags_[i] & kPointInferred) w *= hand_.inferred_weight;
    return w;
}

bool HandFilter::point_usable(std::uint32_t i) const {
    if (!flags_.empty() &&
        (flags_[i] & (kPointFacingSensor | kPointDoubtfulOrientation | kPointOnEdge)))
        return false;
    return !(hand_.require_reachable && !reachable_.empty() && !reachable_[i]);
}

bool HandFilter::point_observed(std::uint32_t i) const {
    return flags_.empty() || !(flags_[i] & kPointInferred);
}

std::uint64_t PlanStats::*HandFilter::counter(Verdict v) {
    switch (v) {
        case kFacingSensor:
            return &PlanStats::removed_facing_sensor;
        case kDoubtfulOrientation:
            return &PlanStats::removed_doubtful_orientation;
        case kTooFewObserved:
            return &PlanStats::removed_too_few_observed;
        case kOnEdge:
            return &PlanStats::removed_on_edge;
        case kSeparation:
            return &PlanStats::removed_min_contact_separation;
        case kSpan:
            return &PlanStats::removed_max_span;
        default:
            return &PlanStats::removed_unreachable;
    }
}

// ---- Ranker ------------------------------------------------------------------------------------

namespace {
constexpr std::size_t kBatch = 256;
// Hand checks per batch (~1 ms each): enough for two cores' parallel work, few wasted at the end.
constexpr std::size_t kHandBatch = 16;
// Descent steps of the second bound (Ranker::kDescentSteps): 10 cut the circumscribed bounds of an
// 800-point torus's ranking from 250,926 (5 steps) to 188,924; 30 and 60 steps cost more than
// they saved.
}  // namespace

bool Ranker::Order::operator()(const Entry& a, const Entry& b) const {
    if (a.value != b.value) return a.value < b.value;
    if ((a.level == final) != (b.level == final)) return a.level == final;
    return (*candidates)[a.candidate].indices > (*candidates)[b.candidate].indices;
}

Ranker::Ranker(const SurfacePoints& points, const WrenchFrame& frame, const PlanParams& params,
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
    if (params.hand_required()) final_ = kHand;
}

void Ranker::add(PlannedGrasp candidate, double bound, bool descended) {
    started_ = true;  // candidates come with their first bound: start() has nothing to do
    const auto id = static_cast<std::uint32_t>(candidates_.size());
    candidates_.push_back(std::move(candidate));
    heap_.push_back(Entry{bound, descended ? kDescent : kSupport, id});
    std::push_heap(heap_.begin(), heap_.end(), order());
}

bool Ranker::refine_top(std::vector<Entry>& batch) {
    batch.clear();
    // A hand's check costs a millisecond: a few at a time, as the top needs them.
    std::size_t hands = 0;
    while (!heap_.empty() && batch.size() < kBatch && heap_.front().level != final_) {
        if (heap_.front().level == kExact && hands == kHandBatch) break;
        std::pop_heap(heap_.begin(), heap_.end(), order());
        const Entry e = heap_.back();
        heap_.pop_back();
        if (e.level == kExact) ++hands;
        batch.push_back(Entry{e.value, static_cast<Level>(e.level + 1), e.candidate});
    }
    if (!evaluate(batch)) return false;
    for (const Entry& e : batch) {
        if (e.level == kDropped) continue;
        heap_.push_back(e);
        std::push_heap(heap_.begin(), heap_.end(), order());
    }
    return true;
}

bool Ranker::fill(std::vector<PlannedGrasp>& selected, std::size_t want) {
    if (!started_ && !start(want)) return interrupted();
    diversity_ = DiversityIndex(stats_.diversity_distance);
    for (const PlannedGrasp& g : selected) diversity_.add(gather(points_.positions, g.indices));
    std::vector<Entry> batch;
    while (!heap_.empty() && selected.size() < want) {
        if (stop_()) return interrupted();
        if (heap_.front().level == final_) {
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
        if (!refine_top(batch)) return interrupted();
    }
    return true;
}

void Ranker::add_exact(PlannedGrasp candidate) {
    started_ = true;
    const auto id = static_cast<std::uint32_t>(candidates_.size());
    const double score = candidate.score();
    candidates_.push_back(std::move(candidate));
    heap_.push_back(Entry{score, kExact, id});
    std::push_heap(heap_.begin(), heap_.end(), order());
}

void Ranker::fill_known(std::vector<PlannedGrasp>& selected, std::size_t want) {
    stats_.ranking_exact = false;
    if (selected.size() >= want) return;
    finishing_ = true;  // only Ctrl-C stops this: a few exact ε more, past the deadline
    std::vector<std::uint32_t> ids;
    estimate_selection(want, 4 * (want - selected.size()), ids, &selected, true);
    finishing_ = false;
    for (const std::uint32_t id : ids) selected.push_back(candidates_[id]);
    std::sort(selected.begin(), selected.end(), better);
}

double Ranker::estimate_selection(std::size_t want, std::size_t probe,
                                  std::vector<std::uint32_t>& selected,
                                  const std::vector<PlannedGrasp>* taken, bool hand) {
    // Rounds of: the greedy diverse selection, in ε order, of the grasps whose exact ε is known;
    // then, while it is short, the exact ε of the next `probe` best bounds that are not similar
    // to a chosen grasp.
    std::vector<std::size_t> by_bound(heap_.size());
    for (std::size_t i = 0; i < heap_.size(); ++i) by_bound[i] = i;
    std::sort(by_bound.begin(), by_bound.end(),
              [this](std::size_t a, std::size_t b) { return order()(heap_[b], heap_[a]); });
    const std::size_t had = taken ? taken->size() : 0;
    diversity_ = DiversityIndex(0.0);
    double phi = 0.0;
    std::size_t cursor = 0;
    std::vector<Entry> known, batch;
    std::vector<std::size_t> slots;
    for (;;) {
        known.clear();
        for (const Entry& e : heap_)
            if (e.level == final_ || (!hand && e.level == kExact)) known.push_back(e);
        std::sort(known.begin(), known.end(),
                  [this](const Entry& a, const Entry& b) { return order()(b, a); });
        DiversityIndex chosen(stats_.diversity_distance);
        if (taken)
            for (const PlannedGrasp& g : *taken) chosen.add(gather(points_.positions, g.indices));
        selected.clear();
        for (const Entry& e : known) {
            if (had + selected.size() >= want) break;
            const auto x = gather(points_.positions, candidates_[e.candidate].indices);
            if (chosen.similar_to_selected(x)) continue;
            chosen.add(x);
            selected.push_back(e.candidate);
            phi = e.value;
        }
        if (had + selected.size() >= want) break;
        batch.clear();
        slots.clear();
        while (cursor < by_bound.size() && batch.size() < probe) {
            const Entry& e = heap_[by_bound[cursor++]];
            if (e.level == final_ || (!hand && e.level == kExact) || e.level == kDropped) continue;
            if (chosen.similar_to_selected(
                    gather(points_.positions, candidates_[e.candidate].indices)))
                continue;
            batch.push_back(Entry{e.value, e.level == kExact ? kHand : kExact, e.candidate});
            slots.push_back(by_bound[cursor - 1]);
        }
        if (batch.empty() || !evaluate(batch)) break;
        if (final_ == kHand && hand) {  // the exact ε, then the hand for those that passed
            std::vector<Entry> hands;
            std::vector<std::size_t> at;
            for (std::size_t j = 0; j < batch.size(); ++j)
                if (batch[j].level == kExact) {
                    hands.push_back(Entry{batch[j].value, kHand, batch[j].candidate});
                    at.push_back(j);
                }
            if (!hands.empty() && !evaluate(hands)) break;
            for (std::size_t j = 0; j < hands.size(); ++j) batch[at[j]] = hands[j];
        }
        for (std::size_t j = 0; j < batch.size(); ++j) heap_[slots[j]] = batch[j];
    }
    heap_.erase(std::remove_if(heap_.begin(), heap_.end(),
                               [](const Entry& e) { return e.level == kDropped; }),
                heap_.end());
    std::make_heap(heap_.begin(), heap_.end(), order());
    return had + selected.size() >= want ? phi : 0.0;
}

double Ranker::tighten(std::size_t want, std::size_t cap, std::size_t probe,
                       std::vector<std::uint32_t>& renumbered,
                       std::vector<std::pair<std::uint32_t, double>>& removed,
                       std::vector<std::uint32_t>& selected, double& phi_out) {
    selected.clear();
    double phi = 0.0;
    if (probe > 0) {
        phi = estimate_selection(want, probe, selected);
        return prune(phi, cap, renumbered, removed, selected, phi_out);
    }
    diversity_ = DiversityIndex(stats_.diversity_distance);
    parking_ = true;
    parked_.clear();
    std::vector<Entry> finals, batch;
    std::size_t count = 0;
    bool stopped = false;
    while (!heap_.empty() && count < want) {
        if (stop_()) {
            stopped = true;
            break;
        }
        if (heap_.front().level == final_) {
            std::pop_heap(heap_.begin(), heap_.end(), order());
            const Entry e = heap_.back();
            heap_.pop_back();
            finals.push_back(e);
            const auto x = gather(points_.positions, candidates_[e.candidate].indices);
            if (diversity_.similar_to_selected(x)) continue;
            diversity_.add(x);
            selected.push_back(e.candidate);
            ++count;
            phi = e.value;
            continue;
        }
        if (!refine_top(batch)) {  // stopped: the heap keeps what it has
            stopped = true;
            break;
        }
    }
    parking_ = false;
    heap_.insert(heap_.end(), finals.begin(), finals.end());
    heap_.insert(heap_.end(), parked_.begin(), parked_.end());
    parked_.clear();
    if (stopped || count < want) phi = 0.0;
    return prune(phi, cap, renumbered, removed, selected, phi_out);
}

double Ranker::prune(double phi, std::size_t cap, std::vector<std::uint32_t>& renumbered,
                     std::vector<std::pair<std::uint32_t, double>>& removed,
                     std::vector<std::uint32_t>& selected, double& phi_out) {
    // Remove what the selection says can never be written and, past the cap, the lower half.
    phi_out = phi;
    if (heap_.size() > cap) {
        std::vector<double> values(heap_.size());
        for (std::size_t i = 0; i < heap_.size(); ++i) values[i] = heap_[i].value;
        const auto middle = values.begin() + static_cast<std::ptrdiff_t>(cap / 2);
        std::nth_element(values.begin(), middle, values.end(), std::greater<double>());
        phi = std::max(phi, *middle);
    }
    removed.clear();
    if (phi > 0.0) {
        std::size_t write = 0;
        for (const Entry& e : heap_) {
            if (e.value < phi)
                removed.emplace_back(e.candidate, e.value);
            else
                heap_[write++] = e;
        }
        heap_.resize(write);
    }
    renumbered.assign(candidates_.size(), 0xFFFFFFFFu);
    std::vector<PlannedGrasp> kept;
    kept.reserve(heap_.size());
    for (Entry& e : heap_) {
        renumbered[e.candidate] = static_cast<std::uint32_t>(kept.size());
        kept.push_back(std::move(candidates_[e.candidate]));
        e.candidate = renumbered[e.candidate];
    }
    candidates_ = std::move(kept);
    std::make_heap(heap_.begin(), heap_.end(), order());
    for (std::uint32_t& id : selected) id = renumbered[id];
    return phi;
}

// Every candidate's first value, and the heap. Writing every grasp needs every exact ε, so then
// the bounds are skipped.
bool Ranker::start(std::size_t want) {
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

// Computes each entry's value at its level, in parallel; false if interrupted.
bool Ranker::evaluate(std::vector<Entry>& entries) {
    const bool exact_test = params_.method == SearchMethod::kPaper;
    const auto halt = [this] { return finishing_ ? cancelled(params_) : stop_(); };
    const auto t0 = Clock::now();
    std::vector<char> failed(entries.size(), 0);
    std::vector<double> hand_seconds(entries.size(), 0.0);
    // Past max_hand_checks the hand is not asked: those entries are dropped unchecked.
    const bool hand_spent =
        params_.max_hand_checks > 0 && stats_.hand_checked >= params_.max_hand_checks;
    const auto each = [&](std::size_t k) {
        if ((k & 1023) == 0 && halt()) return;
        Entry& e = entries[k];
        PlannedGrasp& g = candidates_[e.candidate];
        const auto x = gather(points_.positions, g.indices);
        const auto n = gather(points_.normals, g.indices);
        // Similar to a selected (so better) grasp: it can never be selected. The index is
        // only read while the batch is refined.
        if (e.level > kSupport && diversity_.similar_to_selected(x)) {
            failed[k] = 3;
            return;
        }
        // Every value is a bound of the score, ε × weight (weight > 0 is known for each grasp).
        const double w = g.weight;
        if (e.level == kHand) {  // the value, the exact score, stays; the hand may refuse it
            if (hand_spent) {
                failed[k] = 9;
                return;
            }
            const auto h0 = Clock::now();
            auto placement = std::make_shared<HandPlacement>(params_.hand_check(x, n));
            hand_seconds[k] = seconds_since(h0);
            if (!placement->feasible()) failed[k] = static_cast<char>(10 + placement->cause);
            g.hand = std::move(placement);
        } else if (e.level == kSupport) {
            e.value = w * epsilon_upper_bound(x, n, frame_, qp_);
        } else if (e.level == kDescent) {
            e.value = std::min(e.value, w * epsilon_upper_bound(x, n, frame_, qp_, kDescentSteps));
        } else if (e.level == kCircumscribed) {
            e.value =
                std::min(e.value, w * epsilon_upper_bound_circumscribed(x, n, frame_, qp_, 4));
        } else {
            if (exact_test && !test_force_closure(x, n, frame_, fc_).force_closure) {
                failed[k] = 1;
            } else {
                g.epsilon = ferrari_canny_epsilon(x, n, frame_, qp_);
                e.value = g.score();
                // A ball of zero radius is not a grasp a user can take.
                if (!(g.epsilon > 0.0)) failed[k] = 2;
            }
        }
    };
    if (in_search_)
        tbb::this_task_arena::isolate(
            [&] { tbb::parallel_for(std::size_t{0}, entries.size(), each); });
    else
        arena_.execute([&] { tbb::parallel_for(std::size_t{0}, entries.size(), each); });
    if (halt()) return false;
    for (std::size_t k = 0; k < entries.size(); ++k) {
        Entry& e = entries[k];
        if (failed[k] == 3 && parking_) {  // set aside at the level it had
            parked_.push_back(Entry{e.value, static_cast<Level>(e.level - 1), e.candidate});
            e.level = kDropped;
            continue;
        }
        if (failed[k] == 3) {
            ++stats_.removed_diversity;
            e.level = kDropped;
            continue;
        }
        if (e.level == kDescent) ++stats_.ranking_descent;
        if (e.level == kCircumscribed) ++stats_.ranking_circumscribed;
        if (e.level == kHand && failed[k] == 9) {
            stats_.hand_limit_reached = true;
            stats_.ranking_exact = false;
            e.level = kDropped;
            continue;
        }
        if (e.level == kHand) {
            ++stats_.hand_checked;
            stats_.hand_s += hand_seconds[k];
            ++stats_.hand[failed[k] ? failed[k] - 10 : 0];
            if (failed[k]) e.level = kDropped;
            continue;
        }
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

bool Ranker::interrupted() {
    stats_.stopped_early = stop_.reason();
    stats_.ranking_exact = false;
    return false;
}

}  // namespace fcgrasp::detail
