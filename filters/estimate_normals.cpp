#include "filters/estimate_normals.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <utility>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

enum class NormalStatus : unsigned char { kOk, kTooFew, kDegenerate };

// Relative size of the middle eigenvalue below which the neighbourhood is a line or a point.
constexpr double kDegenerateRatio = 1e-12;
// Below this ratio of middle to largest eigenvalue the closed-form solver is not trusted.
constexpr double kDirectTrustRatio = 1e-4;

/// An exact k-nearest-neighbour kd-tree over fixed points (median splits on the widest axis,
/// leaves of at most kLeaf points stored contiguously), built once and queried concurrently.
class KnnTree {
  public:
    explicit KnnTree(const std::vector<Eigen::Vector3d>& points) : index_(points.size()) {
        std::iota(index_.begin(), index_.end(), 0u);
        nodes_.reserve(2 * points.size() / kLeaf + 2);
        build(points, 0, static_cast<std::uint32_t>(points.size()));
        ordered_.resize(points.size());
        for (std::size_t j = 0; j < index_.size(); ++j) ordered_[j] = points[index_[j]];
    }

    /// The k nearest points to q (q itself included when it is one of them), as (squared
    /// distance, point index) in `heap`, a max-heap on the distance.
    void nearest(const Eigen::Vector3d& q, std::size_t k,
                 std::vector<std::pair<double, std::uint32_t>>& heap) const {
        heap.clear();
        search(0, q, k, heap);
    }

  private:
    static constexpr std::uint32_t kLeaf = 12;
    struct Node {
        std::uint32_t begin, end;
        std::int32_t left = -1, right = -1;  // -1 for a leaf
        int axis = 0;
        double split = 0.0;
    };

    std::int32_t build(const std::vector<Eigen::Vector3d>& points, std::uint32_t begin,
                       std::uint32_t end) {
        const auto id = static_cast<std::int32_t>(nodes_.size());
        nodes_.push_back(Node{begin, end});
        if (end - begin <= kLeaf) return id;
        Eigen::Vector3d lo = points[index_[begin]], hi = lo;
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
        const double split = points[index_[mid]][axis];
        const std::int32_t left = build(points, begin, mid);
        const std::int32_t right = build(points, mid, end);
        nodes_[id].left = left;
        nodes_[id].right = right;
        nodes_[id].axis = axis;
        nodes_[id].split = split;
        return id;
    }

    void search(std::int32_t id, const Eigen::Vector3d& q, std::size_t k,
                std::vector<std::pair<double, std::uint32_t>>& heap) const {
        const Node& node = nodes_[id];
        if (node.left < 0) {
            for (std::uint32_t j = node.begin; j < node.end; ++j) {
                const double d = (ordered_[j] - q).squaredNorm();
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
        const double diff = q[node.axis] - node.split;
        search(diff < 0.0 ? node.left : node.right, q, k, heap);
        if (heap.size() < k || diff * diff < heap.front().first) {
            search(diff < 0.0 ? node.right : node.left, q, k, heap);
        }
    }

    std::vector<std::uint32_t> index_;
    std::vector<Eigen::Vector3d> ordered_;
    std::vector<Node> nodes_;
};

}  // namespace

void EstimateNormalsParams::validate() const {
    if (k < 3) {
        throw InputError(EstimateNormals::kName, "k = " + std::to_string(k) + " must be >= 3");
    }
    if (!std::isfinite(radius) || radius < 0.0) {
        throw InputError(EstimateNormals::kName, "radius = " + number_text(radius) +
                                                     " must be finite and >= 0 (0 = use k)");
    }
}

StageContract EstimateNormals::contract() {
    return {0, kFieldNormals, kFieldInwardNormals | kFieldOrganised};
}

EstimateNormals::EstimateNormals(const Params& p) : params_(p) { params_.validate(); }

Cloud EstimateNormals::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    const std::vector<std::uint32_t> finite = finite_indices(in);
    report.add("non_finite_dropped", static_cast<double>(in.size() - finite.size()));
    const std::size_t n = finite.size();
    const bool use_radius = params_.radius > 0.0;
    if (!use_radius && n < static_cast<std::size_t>(params_.k)) {
        throw InputError(kName, "k = " + std::to_string(params_.k) + " needs at least " +
                                    std::to_string(params_.k) + " finite points, the input has " +
                                    std::to_string(n) + "; lower k");
    }
    std::vector<Eigen::Vector3d> positions(n);
    for (std::size_t j = 0; j < n; ++j) positions[j] = in.positions[finite[j]];
    // k mode: our kd-tree (exact, about twice as fast as FLANN's here); radius mode: FLANN.
    std::optional<KnnTree> knn;
    pcl::PointCloud<pcl::PointXYZ>::Ptr xyz;
    pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);
    if (use_radius) {
        xyz = to_pcl_xyz(positions);
        tree.setInputCloud(xyz);
    } else {
        knn.emplace(positions);
    }

    std::vector<Eigen::Vector3d> normals(n);
    std::vector<NormalStatus> status(n, NormalStatus::kOk);
    // KdTreeFLANN queries are const and thread-safe (pcl::NormalEstimationOMP relies on it).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
        pcl::Indices nn;
        std::vector<float> sqr;
        std::vector<std::pair<double, std::uint32_t>> heap;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            int found = 0;
            if (use_radius) {
                found = tree.radiusSearch((*xyz)[i], params_.radius, nn, sqr);
            } else {
                knn->nearest(positions[i], static_cast<std::size_t>(params_.k), heap);
                nn.resize(heap.size());
                for (std::size_t j = 0; j < heap.size(); ++j)
                    nn[j] = static_cast<int>(heap[j].second);
                found = static_cast<int>(heap.size());
            }
            if (found < 3) {
                status[i] = NormalStatus::kTooFew;
                continue;
            }
            // Moments about the query point, which lies inside its neighbourhood.
            Eigen::Vector3d sum = Eigen::Vector3d::Zero();
            Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
            for (int j = 0; j < found; ++j) {
                const Eigen::Vector3d d = positions[nn[j]] - positions[i];
                sum += d;
                outer += d * d.transpose();
            }
            const double count = static_cast<double>(found);
            const Eigen::Matrix3d covariance =
                outer / count - (sum / count) * (sum / count).transpose();
            // Closed-form 3x3 solver (as pcl::eigen33), a few times faster than the QR
            // iteration. Near-repeated small eigenvalues (a line or a point) are where its cubic
            // roots lose about half the digits, so those neighbourhoods are re-solved
            // iteratively before the degeneracy test.
            Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
            solver.computeDirect(covariance);
            if (!(solver.eigenvalues()[1] > kDirectTrustRatio * solver.eigenvalues()[2])) {
                solver.compute(covariance);
            }
            const Eigen::Vector3d& eigenvalues = solver.eigenvalues();
            if (!(eigenvalues[1] > kDegenerateRatio * eigenvalues[2])) {
                status[i] = NormalStatus::kDegenerate;
                continue;
            }
            normals[i] = solver.eigenvectors().col(0).normalized();
        }
    });

    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    std::vector<Eigen::Vector3d> kept_normals;
    kept_normals.reserve(n);
    std::size_t too_few = 0, degenerate = 0;
    for (std::size_t j = 0; j < n; ++j) {
        if (status[j] == NormalStatus::kTooFew) {
            ++too_few;
        } else if (status[j] == NormalStatus::kDegenerate) {
            ++degenerate;
        } else {
            keep.push_back(finite[j]);
            kept_normals.push_back(normals[j]);
        }
    }
    report.add("too_few_neighbors_dropped", static_cast<double>(too_few));
    report.add("degenerate_dropped", static_cast<double>(degenerate));
    require_points_left(kName, keep.size(), in.size(),
                        use_radius ? "no point has 3 neighbours spanning a plane within radius = " +
                                         number_text(params_.radius) + " m; raise radius"
                                   : "every neighbourhood of k = " + std::to_string(params_.k) +
                                         " points is collinear; raise k");
    Cloud out = in.subset(keep);
    out.normals = std::move(kept_normals);
    out.normals_inward = false;
    return out;
}

}  // namespace fcgrasp
