#include "geometry/knn_tree.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace fcgrasp {

KnnTree::KnnTree(const std::vector<Eigen::Vector3f>& points) : index_(points.size()) {
    std::iota(index_.begin(), index_.end(), 0u);
    nodes_.reserve(2 * points.size() / kLeaf + 2);
    if (!points.empty()) build(points, 0, static_cast<std::uint32_t>(points.size()));
    ordered_.resize(points.size());
    for (std::size_t j = 0; j < index_.size(); ++j) ordered_[j] = points[index_[j]];
}

std::int32_t KnnTree::build(const std::vector<Eigen::Vector3f>& points, std::uint32_t begin,
                            std::uint32_t end) {
    const auto id = static_cast<std::int32_t>(nodes_.size());
    nodes_.push_back(Node{begin, end});
    if (end - begin <= kLeaf) return id;
    Eigen::Vector3f lo = points[index_[begin]], hi = lo;
    for (std::uint32_t j = begin + 1; j < end; ++j) {
        lo = lo.cwiseMin(points[index_[j]]);
        hi = hi.cwiseMax(points[index_[j]]);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(
        index_.begin() + begin, index_.begin() + mid, index_.begin() + end,
        [&](std::uint32_t a, std::uint32_t b) { return points[a][axis] < points[b][axis]; });
    const float split = points[index_[mid]][axis];
    const std::int32_t left = build(points, begin, mid);
    const std::int32_t right = build(points, mid, end);
    nodes_[id].left = left;
    nodes_[id].right = right;
    nodes_[id].axis = axis;
    nodes_[id].split = split;
    return id;
}

void KnnTree::nearest(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbour>& heap) const {
    heap.clear();
    if (!nodes_.empty() && k > 0) search(0, q, k, heap);
}

void KnnTree::nearest_sorted(const Eigen::Vector3f& q, std::size_t k,
                             std::vector<Neighbour>& out) const {
    nearest(q, k, out);
    std::sort(out.begin(), out.end());
}

void KnnTree::nearest_k(const Eigen::Vector3f& q, std::size_t k, std::vector<float>& distances,
                        std::vector<std::uint32_t>& indices) const {
    distances.resize(k);
    indices.resize(k);
    std::size_t count = 0;
    if (!nodes_.empty() && k > 0) search_sorted(0, q, k, distances.data(), indices.data(), count);
    distances.resize(count);
    indices.resize(count);
}

void KnnTree::search_sorted(std::int32_t id, const Eigen::Vector3f& q, std::size_t k, float* d,
                            std::uint32_t* idx, std::size_t& count) const {
    const Node& node = nodes_[id];
    if (node.left < 0) {
        for (std::uint32_t j = node.begin; j < node.end; ++j) {
            const float dist = (ordered_[j] - q).squaredNorm();
            if (count == k && !(dist < d[k - 1])) continue;
            // Insert keeping d ascending (ties: the earlier stays first).
            std::size_t pos = count < k ? count++ : k - 1;
            while (pos > 0 && dist < d[pos - 1]) {
                d[pos] = d[pos - 1];
                idx[pos] = idx[pos - 1];
                --pos;
            }
            d[pos] = dist;
            idx[pos] = index_[j];
        }
        return;
    }
    const float diff = q[node.axis] - node.split;
    search_sorted(diff < 0.0f ? node.left : node.right, q, k, d, idx, count);
    if (count < k || diff * diff < d[k - 1])
        search_sorted(diff < 0.0f ? node.right : node.left, q, k, d, idx, count);
}

void KnnTree::within(const Eigen::Vector3f& q, float radius, std::vector<Neighbour>& out) const {
    out.clear();
    if (!nodes_.empty()) search_within(0, q, radius * radius, out);
}

void KnnTree::search(std::int32_t id, const Eigen::Vector3f& q, std::size_t k,
                     std::vector<Neighbour>& heap) const {
    const Node& node = nodes_[id];
    if (node.left < 0) {
        for (std::uint32_t j = node.begin; j < node.end; ++j) {
            const float d = (ordered_[j] - q).squaredNorm();
            if (heap.size() < k) {
                heap.emplace_back(d, index_[j]);
                std::push_heap(heap.begin(), heap.end());
            } else if (d < heap.front().first) {
                std::pop_heap(heap.begin(), heap.end());
                heap.back() = {d, index_[j]};
                std::push_heap(heap.begin(), heap.end());
            }
        }
        return;
    }
    // Points left of the split have coordinate <= split, right ones >= split.
    const float diff = q[node.axis] - node.split;
    search(diff < 0.0f ? node.left : node.right, q, k, heap);
    if (heap.size() < k || diff * diff < heap.front().first) {
        search(diff < 0.0f ? node.right : node.left, q, k, heap);
    }
}

void KnnTree::search_within(std::int32_t id, const Eigen::Vector3f& q, float r2,
                            std::vector<Neighbour>& out) const {
    const Node& node = nodes_[id];
    if (node.left < 0) {
        for (std::uint32_t j = node.begin; j < node.end; ++j) {
            const float d = (ordered_[j] - q).squaredNorm();
            if (d <= r2) out.emplace_back(d, index_[j]);
        }
        return;
    }
    const float diff = q[node.axis] - node.split;
    search_within(diff < 0.0f ? node.left : node.right, q, r2, out);
    if (diff * diff <= r2) search_within(diff < 0.0f ? node.right : node.left, q, r2, out);
}

double median_spacing(const std::vector<Eigen::Vector3f>& points, std::size_t samples) {
    if (points.size() < 2) return 0.0;
    const KnnTree tree(points);
    std::vector<double> d;
    std::vector<KnnTree::Neighbour> nn;
    const std::size_t stride =
        std::max<std::size_t>(1, points.size() / std::max<std::size_t>(1, samples));
    for (std::size_t i = 0; i < points.size(); i += stride) {
        tree.nearest_sorted(points[i], 2, nn);
        if (nn.size() == 2) d.push_back(std::sqrt(static_cast<double>(nn[1].first)));
    }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    return d[d.size() / 2];
}

}  // namespace fcgrasp
