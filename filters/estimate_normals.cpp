#include "filters/estimate_normals.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <utility>

#include "filters/stages_common.hpp"
#include "geometry/knn_tree.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

enum class NormalStatus : unsigned char { kOk, kTooFew, kDegenerate };

// Relative size of the middle eigenvalue below which the neighbourhood is a line or a point.
constexpr double kDegenerateRatio = 1e-12;
// Below this ratio of middle to largest eigenvalue the closed-form solver is not trusted.
constexpr double kDirectTrustRatio = 1e-4;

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

StageContract EstimateNormals::contract() const {
    StageContract c;
    c.makes = kFieldNormals;
    c.removes = kFieldInwardNormals;
    c.selects = true;
    return c;
}

EstimateNormals::EstimateNormals(const Params& p) : params_(p) { params_.validate(); }

StageOutput EstimateNormals::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    const std::size_t n = in.size();
    const bool use_radius = params_.radius > 0.0;
    if (!use_radius && n < static_cast<std::size_t>(params_.k)) {
        throw InputError(kName, "k = " + std::to_string(params_.k) + " needs at least " +
                                    std::to_string(params_.k) + " points, the input has " +
                                    std::to_string(n) + "; lower k");
    }
    const std::vector<Eigen::Vector3f>& positions = in.positions;
    const KnnTree tree(positions);

    std::vector<Eigen::Vector3f> normals(n);
    std::vector<float> variation(n, 0.0f);
    std::vector<NormalStatus> status(n, NormalStatus::kOk);
    // Queries in the tree's leaf order, so neighbouring queries share cache lines.
    const std::vector<std::uint32_t>& order = tree.leaf_order();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
        std::vector<KnnTree::Neighbour> within;
        std::vector<float> d2;
        std::vector<std::uint32_t> nn;
        for (std::size_t r = range.begin(); r != range.end(); ++r) {
            const std::size_t i = order[r];
            if (use_radius) {
                tree.within(positions[i], static_cast<float>(params_.radius), within);
                nn.resize(within.size());
                for (std::size_t j = 0; j < within.size(); ++j) nn[j] = within[j].second;
            } else {
                tree.nearest_k(positions[i], static_cast<std::size_t>(params_.k), d2, nn);
            }
            const int found = static_cast<int>(nn.size());
            if (found < 3) {
                status[i] = NormalStatus::kTooFew;
                continue;
            }
            // Moments about the query point, which lies inside its neighbourhood.
            Eigen::Vector3d sum = Eigen::Vector3d::Zero();
            Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
            const Eigen::Vector3d q = positions[i].cast<double>();
            for (int j = 0; j < found; ++j) {
                const Eigen::Vector3d d = positions[nn[j]].cast<double>() - q;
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
            normals[i] = solver.eigenvectors().col(0).normalized().cast<float>();
            variation[i] = static_cast<float>(std::max(0.0, eigenvalues[0]) /
                                              std::max(1e-300, eigenvalues.sum()));
        }
    });

    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    std::vector<Eigen::Vector3f> kept_normals;
    kept_normals.reserve(n);
    PointField kept_variation{kSurfaceVariationField, {}};
    kept_variation.values.reserve(n);
    std::size_t too_few = 0, degenerate = 0;
    for (std::size_t j = 0; j < n; ++j) {
        if (status[j] == NormalStatus::kTooFew) {
            ++too_few;
        } else if (status[j] == NormalStatus::kDegenerate) {
            ++degenerate;
        } else {
            keep.push_back(static_cast<std::uint32_t>(j));
            kept_normals.push_back(normals[j]);
            kept_variation.values.push_back(variation[j]);
        }
    }
    report.add("too_few_neighbors_dropped", static_cast<double>(too_few));
    report.add("degenerate_dropped", static_cast<double>(degenerate));
    require_points_left(kName, keep.size(), in.size(),
                        use_radius ? "no point has 3 neighbours spanning a plane within radius = " +
                                         number_text(params_.radius) + " m; raise radius"
                                   : "every neighbourhood of k = " + std::to_string(params_.k) +
                                         " points is collinear; raise k");
    StageOutput out = StageOutput::selection(std::move(keep));
    out.normals = std::move(kept_normals);
    out.fields.push_back(std::move(kept_variation));
    out.normals_inward = false;
    return out;
}

}  // namespace fcgrasp
