#pragma once
/// An exact kd-tree over fixed float32 points for k-nearest and radius queries, built once and
/// queried concurrently (the stages' neighbour searches; PCL's KdTreeFLANN is the tests' oracle).
#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

namespace fcgrasp {

class KnnTree {
  public:
    /// (squared distance, point index) pairs.
    using Neighbour = std::pair<float, std::uint32_t>;

    /// Builds over `points` (finite; copied into leaf order, so `points` may go away).
    explicit KnnTree(const std::vector<Eigen::Vector3f>& points);

    /// The k nearest points to q (q itself included when it is one of them), as a max-heap on
    /// the squared distance in `heap` (front = the farthest of them). Fewer when the tree has
    /// fewer than k points.
    void nearest(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbour>& heap) const;

    /// The k nearest, sorted by distance (ties by index).
    void nearest_sorted(const Eigen::Vector3f& q, std::size_t k, std::vector<Neighbour>& out) const;

    /// Every point within `radius` of q (distance <= radius), in no particular order.
    void within(const Eigen::Vector3f& q, float radius, std::vector<Neighbour>& out) const;

    /// The k nearest, sorted by distance, into `distances` (squared) and `indices` (resized to
    /// at most k): the fast path of the stages, without a heap.
    void nearest_k(const Eigen::Vector3f& q, std::size_t k, std::vector<float>& distances,
                   std::vector<std::uint32_t>& indices) const;

    std::size_t size() const { return index_.size(); }
    /// The points' indices in leaf order: queries in this order touch memory in sequence.
    const std::vector<std::uint32_t>& leaf_order() const { return index_; }

  private:
    static constexpr std::uint32_t kLeaf = 12;
    struct Node {
        std::uint32_t begin, end;
        std::int32_t left = -1, right = -1;  // -1 for a leaf
        int axis = 0;
        float split = 0.0f;
    };
    std::int32_t build(const std::vector<Eigen::Vector3f>& points, std::uint32_t begin,
                       std::uint32_t end);
    void search(std::int32_t id, const Eigen::Vector3f& q, std::size_t k,
                std::vector<Neighbour>& heap) const;
    /// Sorted k-best insertion: d[0..count) ascending, bound = d[k-1] once full.
    void search_sorted(std::int32_t id, const Eigen::Vector3f& q, std::size_t k, float* d,
                       std::uint32_t* idx, std::size_t& count) const;
    void search_within(std::int32_t id, const Eigen::Vector3f& q, float r2,
                       std::vector<Neighbour>& out) const;

    std::vector<std::uint32_t> index_;
    std::vector<Eigen::Vector3f> ordered_;
    std::vector<Node> nodes_;
};

/// The median distance from a point of `points` to its nearest other point, over an even sample of
/// about `samples` of them (the spacing of a scan or a voxel grid), metres; 0 for fewer than 2.
double median_spacing(const std::vector<Eigen::Vector3f>& points, std::size_t samples = 500);

}  // namespace fcgrasp
