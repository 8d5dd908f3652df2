#include "filters/estimate_normals.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

enum class NormalStatus : unsigned char { kOk, kTooFew, kDegenerate };

// Relative size of the middle eigenvalue below which the neighbourhood is a line or a point.
constexpr double kDegenerateRatio = 1e-12;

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
    Cloud finite = finite_copy(in, report);
    const std::size_t n = finite.size();
    const bool use_radius = params_.radius > 0.0;
    if (!use_radius && n < static_cast<std::size_t>(params_.k)) {
        throw InputError(kName, "k = " + std::to_string(params_.k) + " needs at least " +
                                    std::to_string(params_.k) + " finite points, the input has " +
                                    std::to_string(n) + "; lower k");
    }
    const auto xyz = to_pcl_xyz(finite.positions);
    pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);
    tree.setInputCloud(xyz);

    std::vector<Eigen::Vector3d> normals(n);
    std::vector<NormalStatus> status(n, NormalStatus::kOk);
    // KdTreeFLANN queries are const and thread-safe (pcl::NormalEstimationOMP relies on it).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const auto& range) {
        pcl::Indices nn;
        std::vector<float> sqr;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            const int found = use_radius ? tree.radiusSearch((*xyz)[i], params_.radius, nn, sqr)
                                         : tree.nearestKSearch((*xyz)[i], params_.k, nn, sqr);
            if (found < 3) {
                status[i] = NormalStatus::kTooFew;
                continue;
            }
            Eigen::Vector3d mean = Eigen::Vector3d::Zero();
            for (int j = 0; j < found; ++j) mean += finite.positions[nn[j]];
            mean /= static_cast<double>(found);
            Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
            for (int j = 0; j < found; ++j) {
                const Eigen::Vector3d d = finite.positions[nn[j]] - mean;
                covariance += d * d.transpose();
            }
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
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
    std::size_t too_few = 0, degenerate = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (status[i] == NormalStatus::kTooFew) {
            ++too_few;
        } else if (status[i] == NormalStatus::kDegenerate) {
            ++degenerate;
        } else {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("too_few_neighbors_dropped", static_cast<double>(too_few));
    report.add("degenerate_dropped", static_cast<double>(degenerate));
    require_points_left(kName, keep.size(), in.size(),
                        use_radius ? "no point has 3 neighbours spanning a plane within radius = " +
                                         number_text(params_.radius) + " m; raise radius"
                                   : "every neighbourhood of k = " + std::to_string(params_.k) +
                                         " points is collinear; raise k");
    finite.normals = std::move(normals);
    finite.normals_inward = false;
    return finite.subset(keep);
}

}  // namespace fcgrasp
