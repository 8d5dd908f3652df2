#include "grasp/streaming.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "grasp/certificate.hpp"

namespace fcgrasp::detail {
namespace {
constexpr std::size_t kFlushAt = 4096;  // arrivals a worker buffers before it takes the lock
// Arrivals a worker buffers at most (48 bytes each) while another holds the lock.
constexpr std::size_t kMaxBuffered = std::size_t{1} << 18;
// The first tightening, at this many candidates; then each time the heap has doubled since.
constexpr std::size_t kFirstTighten = std::size_t{1} << 16;
}  // namespace

StreamingPool::StreamingPool(const SurfacePoints& points, const PlanParams& params,
                             const WrenchFrame& frame, const HandFilter& filter, Ranker& ranker,
                             std::vector<PlannedGrasp>& candidates, PlanStats& stats,
                             double cos_theta, std::size_t want)
    : points_(points),
      params_(params),
      frame_(frame),
      filter_(filter),
      ranker_(ranker),
      candidates_(candidates),
      stats_(stats),
      cos_theta_(cos_theta),
      want_(want),
      next_tighten_(std::min(params.max_candidates, std::max(kFirstTighten, 4 * want))) {
    qp_.half_angle_deg = params.search.half_angle_deg;
    qp_.cone_edges = params.cone_edges;
}

void StreamingPool::start(int workers) {
    if (buffers_.size() < static_cast<std::size_t>(workers))
        buffers_.resize(static_cast<std::size_t>(workers));
}

void StreamingPool::note_removed(std::uint32_t item, double bound) {
    if (item == kNoItem) return;
    if (item >= removed_max_.size()) removed_max_.resize(std::size_t{item} + 1, -1.0);
    removed_max_[item] = std::max(removed_max_[item], bound);
}

void StreamingPool::pruned(int worker, std::uint32_t item, double bound) {
    if (!(bound > 0.0)) return;  // no grasp of them could be written at all
    auto& pruned = buffers_[static_cast<std::size_t>(worker)].pruned;
    if (!pruned.empty() && pruned.back().first == item)
        pruned.back().second = std::max(pruned.back().second, bound);
    else
        pruned.emplace_back(item, bound);
}

void StreamingPool::found(int worker, const FoundGrasp* grasps, std::size_t count,
                          std::uint32_t item, std::uint64_t order) {
    Buffer& b = buffers_[static_cast<std::size_t>(worker)];
    for (std::size_t i = 0; i < count; ++i) b.raw.push_back(Arrival{grasps[i], order, item});
    if (b.raw.size() >= kFlushAt) flush(b, false);
}

bool StreamingPool::lock_or_defer(std::unique_lock<std::mutex>& lock, const Buffer& b, bool force) {
    if (force || b.raw.size() >= kMaxBuffered) {
        lock.lock();
        return true;
    }
    return lock.try_lock();
}

void StreamingPool::flush(Buffer& b, bool force) {
    // A worker never waits for another's ranking work (a tightening takes seconds): it keeps
    // searching and buffering until the lock is free, or its buffer is full.
    if (!b.fresh.empty()) {
        std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
        if (!lock_or_defer(lock, b, force)) return;
        admit_locked(b);
    }
    if (b.raw.empty()) return;
    if (!revisit_)
        for (const Arrival& a : b.raw) b.counter.add(key_of(a.grasp.indices));
    // 1. Repeats: of a pooled grasp (its certificate becomes the one of the smallest order key,
    // so that it does not depend on which worker came first), of a grasp between the locks, or
    // of one seen before.
    {
        std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
        if (!lock_or_defer(lock, b, force)) return;
        for (const Arrival& a : b.raw) {
            const std::uint64_t key = key_of(a.grasp.indices);
            const std::uint32_t id = pooled_.find(key);
            if (id != KeyIndex::kAbsent) {
                if (a.order < orders_[id] &&
                    check_certificate(points_, a.grasp.indices, a.grasp.certificate, cos_theta_)) {
                    candidates_[id].certificate = a.grasp.certificate;
                    orders_[id] = a.order;
                }
                continue;
            }
            const auto pending = pending_.find(key);
            if (pending != pending_.end()) {
                if (a.order < pending->second.order) pending->second = a;
                continue;
            }
            if (!revisit_ && exact_ && !seen_.add(key)) continue;
            pending_.emplace(key, a);
            b.fresh.push_back(a);
        }
        if (exact_ && seen_.size() > kExactDistinctLimit) {
            exact_ = false;
            seen_.clear();
        }
    }
    if (!revisit_) fresh_.fetch_add(b.fresh.size(), std::memory_order_relaxed);
    b.raw.clear();

    // 2. Outside the lock, in parallel across workers: certificate, hand filters, first bound.
    const double tau = tau_.load(std::memory_order_relaxed);
    std::size_t polled = 0;
    for (const Arrival& a : b.fresh) {
        if ((++polled & 255) == 0 && (cancelled(params_) || past_deadline())) {
            // Ctrl-C (the result is discarded), or the search's share of the budget is over:
            // the rest counts as not visited.
            b.removed.dropped_at_deadline += b.fresh.size() - (polled - 1);
            break;
        }
        const ContactIndices& q = a.grasp.indices;
        if (!check_certificate(points_, q, a.grasp.certificate, cos_theta_)) {
            ++b.removed.failed_certificate;
            continue;
        }
        const HandFilter::Verdict verdict = filter_(q);
        if (verdict != HandFilter::kKept) {
            b.removed.*HandFilter::counter(verdict) += 1;
            continue;
        }
        const auto x = gather(points_.positions, q);
        const auto n = gather(points_.normals, q);
        // Bounds of the ranking's key, the score ε × weight.
        const double weight = filter_.weight(q);
        double bound = weight * epsilon_upper_bound(x, n, frame_, qp_);
        // Past the first bound, the second here too: in parallel, and half the candidates kept.
        if (tau > 0.0 && bound >= tau) {
            bound = std::min(
                bound, weight * epsilon_upper_bound(x, n, frame_, qp_, Ranker::kDescentSteps));
            ++b.removed.ranking_descent;
        }
        if (bound < tau) {
            ++b.removed.ranking_pruned;
            if (b.pruned.empty() || b.pruned.back().first != a.item)
                b.pruned.emplace_back(a.item, bound);
            else
                b.pruned.back().second = std::max(b.pruned.back().second, bound);
            continue;
        }
        Candidate c;
        c.grasp.indices = q;
        c.grasp.certificate = a.grasp.certificate;
        c.grasp.reachable = filter_.reachability(q);
        c.grasp.weight = weight;
        c.bound = bound;
        c.descended = tau > 0.0;
        c.order = a.order;
        c.item = a.item;
        b.kept.push_back(std::move(c));
    }

    std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
    if (lock_or_defer(lock, b, force)) admit_locked(b);  // else at the next flush
}

// 3. Into the ranking's heap, with the smallest-order certificate seen meanwhile.
void StreamingPool::admit_locked(Buffer& b) {
    std::size_t next = 0;  // kept is a subsequence of fresh, in the same order
    for (const Arrival& a : b.fresh) {
        const auto it = pending_.find(key_of(a.grasp.indices));
        if (next < b.kept.size() && b.kept[next].grasp.indices == a.grasp.indices) {
            Candidate& c = b.kept[next++];
            if (it != pending_.end() && it->second.order < c.order &&
                check_certificate(points_, c.grasp.indices, it->second.grasp.certificate,
                                  cos_theta_)) {
                c.grasp.certificate = it->second.grasp.certificate;
                c.order = it->second.order;
            }
        }
        if (it != pending_.end()) pending_.erase(it);
    }
    b.fresh.clear();
    const double now_tau = tau_.load(std::memory_order_relaxed);
    for (Candidate& c : b.kept) {
        const std::uint64_t key = key_of(c.grasp.indices);
        if (pooled_.find(key) != KeyIndex::kAbsent) continue;  // (only once exact_ is off)
        if (c.bound < now_tau) {
            ++stats_.ranking_pruned;
            note_removed(c.item, c.bound);
            continue;
        }
        pooled_.insert(key, static_cast<std::uint32_t>(candidates_.size()));
        orders_.push_back(c.order);
        items_.push_back(c.item);
        ranker_.add(std::move(c.grasp), c.bound, c.descended);
    }
    b.kept.clear();
    for (const auto& [item, bound] : b.pruned) note_removed(item, bound);
    b.pruned.clear();
    if (revisit_) {  // repeats: counted in the first pass
        b.removed = PlanStats{};
        return;
    }
    stats_.failed_certificate += b.removed.failed_certificate;
    stats_.removed_facing_sensor += b.removed.removed_facing_sensor;
    stats_.removed_doubtful_orientation += b.removed.removed_doubtful_orientation;
    stats_.removed_too_few_observed += b.removed.removed_too_few_observed;
    stats_.removed_on_edge += b.removed.removed_on_edge;
    stats_.removed_min_contact_separation += b.removed.removed_min_contact_separation;
    stats_.removed_max_span += b.removed.removed_max_span;
    stats_.removed_unreachable += b.removed.removed_unreachable;
    stats_.ranking_pruned += b.removed.ranking_pruned;
    stats_.ranking_descent += b.removed.ranking_descent;
    stats_.dropped_at_deadline += b.removed.dropped_at_deadline;
    b.removed = PlanStats{};
    stats_.pool_peak = std::max<std::uint64_t>(stats_.pool_peak, ranker_.size());
    // While the search runs, an estimate of the selection: cheap, and usually an underestimate.
    if (ranker_.size() >= next_tighten_) tighten_locked(params_.max_candidates, 4 * want_);
}

double StreamingPool::tighten_locked(std::size_t cap, std::size_t probe) {
    const std::size_t before = ranker_.size();
    std::vector<std::uint32_t> renumbered;
    std::vector<std::pair<std::uint32_t, double>> removed;
    double phi = 0.0;
    const double tau = ranker_.tighten(want_, cap, probe, renumbered, removed, selected_, phi);
    for (const auto& [id, bound] : removed) note_removed(items_[id], bound);
    std::vector<std::uint64_t> orders(candidates_.size());
    std::vector<std::uint32_t> items(candidates_.size());
    for (std::size_t old = 0; old < renumbered.size(); ++old)
        if (renumbered[old] != 0xFFFFFFFFu) {
            orders[renumbered[old]] = orders_[old];
            items[renumbered[old]] = items_[old];
        }
    orders_ = std::move(orders);
    items_ = std::move(items);
    pooled_.clear();
    for (std::size_t i = 0; i < candidates_.size(); ++i)
        pooled_.insert(key_of(candidates_[i].indices), static_cast<std::uint32_t>(i));
    stats_.ranking_pruned += before - ranker_.size();
    ++stats_.ranking_tightenings;
    // The threshold of the moment: it may go down as well as up (see unsettled_items).
    tau_.store(tau, std::memory_order_relaxed);
    next_tighten_ = std::min(params_.max_candidates, std::max(next_tighten_, 2 * ranker_.size()));
    if (next_tighten_ <= ranker_.size()) next_tighten_ = ranker_.size() + kFlushAt;
    return phi;
}

void StreamingPool::end_pass() {
    for (Buffer& b : buffers_) {
        flush(b, true);
        // What the search skipped after the buffer's last grasps.
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& [item, bound] : b.pruned) note_removed(item, bound);
        b.pruned.clear();
    }
}

double StreamingPool::unsettled_items(std::vector<std::uint32_t>& items) {
    // No cap here: what is removed now must stay removed.
    const double phi = tighten_locked(std::numeric_limits<std::size_t>::max(), 0);
    items.clear();
    for (std::size_t k = 0; k < removed_max_.size(); ++k)
        if (removed_max_[k] >= phi && removed_max_[k] >= 0.0)
            items.push_back(static_cast<std::uint32_t>(k));
    return phi;
}

void StreamingPool::begin_revisit(double phi, const std::vector<std::uint32_t>& items) {
    revisit_ = true;
    for (const std::uint32_t k : items)
        if (k < removed_max_.size()) removed_max_[k] = -1.0;  // noted again by the visit
    tau_.store(phi, std::memory_order_relaxed);
    next_tighten_ = std::numeric_limits<std::size_t>::max();  // the threshold stays phi
}

std::vector<PlannedGrasp> StreamingPool::selection() const {
    std::vector<PlannedGrasp> out;
    for (const std::uint32_t id : selected_) out.push_back(candidates_[id]);
    return out;
}

bool StreamingPool::add_refined(PlannedGrasp grasp) {
    const std::uint64_t key = key_of(grasp.indices);
    if (pooled_.find(key) != KeyIndex::kAbsent) return false;
    pooled_.insert(key, static_cast<std::uint32_t>(candidates_.size()));
    orders_.push_back(std::numeric_limits<std::uint64_t>::max());
    items_.push_back(kNoItem);
    ranker_.add_exact(std::move(grasp));
    return true;
}

void StreamingPool::finish() {
    DistinctCounter all;
    for (const Buffer& b : buffers_) all.merge(b.counter);
    std::uint64_t distinct = 0;
    if (exact_) {
        distinct = seen_.size();
    } else {
        distinct = static_cast<std::uint64_t>(std::llround(all.estimate()));
        stats_.num_grasps_estimated = true;
    }
    stats_.search.num_grasps = distinct;
    stats_.num_grasps = distinct - std::min(distinct, stats_.failed_certificate);
    const std::uint64_t removed = stats_.removed_facing_sensor +
                                  stats_.removed_doubtful_orientation +
                                  stats_.removed_too_few_observed + stats_.removed_on_edge +
                                  stats_.removed_min_contact_separation + stats_.removed_max_span +
                                  stats_.removed_unreachable;
    stats_.num_output_candidates = stats_.num_grasps - std::min(stats_.num_grasps, removed);
    seen_.clear();
    pooled_.clear();
    std::vector<std::uint64_t>().swap(orders_);
    std::vector<std::uint32_t>().swap(items_);
}

}  // namespace fcgrasp::detail
