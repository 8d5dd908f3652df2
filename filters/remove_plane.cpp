#include "filters/remove_plane.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

constexpr double kConfidence = 0.99;

struct PlaneFit {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
};

std::size_t count_inliers(const std::vector<Eigen::Vector3d>& points, const PlaneFit& plane,
                          double distance) {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, points.size(), 4096), std::size_t{0},
        [&](const auto& range, std::size_t count) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                if (std::abs(plane.normal.dot(points[i]) + plane.offset) <= distance) ++count;
            }
            return count;
        },
        [](std::size_t a, std::size_t b) { return a + b; });
}

// Total least squares: the normal is the eigenvector of the smallest covariance eigenvalue.
PlaneFit fit_plane(const std::vector<Eigen::Vector3d>& points, const PlaneFit& current,
                   double distance) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::size_t count = 0;
    for (const Eigen::Vector3d& p : points) {
        if (std::abs(current.normal.dot(p) + current.offset) <= distance) {
            mean += p;
            ++count;
        }
    }
    mean /= static_cast<double>(count);
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3d& p : points) {
        if (std::abs(current.normal.dot(p) + current.offset) <= distance) {
            const Eigen::Vector3d d = p - mean;
            covariance += d * d.transpose();
        }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    PlaneFit fit;
    fit.normal = solver.eigenvectors().col(0).normalized();
    fit.offset = -fit.normal.dot(mean);
    return fit;
}

}  // namespace

void RemovePlaneParams::validate() const {
    if (!std::isfinite(distance) || !(distance > 0.0)) {
        throw InputError(RemovePlane::kName,
                         "distance = " + number_text(distance) + " must be finite and > 0");
    }
    if (max_iterations < 1) {
        throw InputError(RemovePlane::kName,
                         "max_iterations = " + std::to_string(max_iterations) + " must be >= 1");
    }
    if (min_inliers < 3) {
        throw InputError(RemovePlane::kName,
                         "min_inliers = " + std::to_string(min_inliers) + " must be >= 3");
    }
}

StageContract RemovePlane::contract() { return {0, kFieldSupportPlane, kFieldOrganised}; }

RemovePlane::RemovePlane(const Params& p) : params_(p) { params_.validate(); }

Cloud RemovePlane::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    Cloud finite = finite_copy(in, report);
    const std::vector<Eigen::Vector3d>& points = finite.positions;
    const std::size_t n = points.size();

    PlaneFit best;
    std::size_t best_count = 0;
    int iterations = 0;
    if (n >= 3) {
        std::mt19937_64 rng(params_.seed);
        double needed = static_cast<double>(params_.max_iterations);
        while (iterations < params_.max_iterations && iterations < needed) {
            ++iterations;
            const std::uint64_t a = uniform_below(rng, n);
            std::uint64_t b = uniform_below(rng, n - 1);
            if (b >= a) ++b;
            std::uint64_t c = uniform_below(rng, n - 2);
            // Map c onto [0, n) \ {a, b} by skipping the two taken indices in ascending order.
            if (c >= std::min(a, b)) ++c;
            if (c >= std::max(a, b)) ++c;
            const Eigen::Vector3d cross = (points[b] - points[a]).cross(points[c] - points[a]);
            const double length = cross.norm();
            if (!(length > 0.0)) continue;
            PlaneFit hypothesis;
            hypothesis.normal = cross / length;
            hypothesis.offset = -hypothesis.normal.dot(points[a]);
            const std::size_t count = count_inliers(points, hypothesis, params_.distance);
            if (count > best_count) {
                best_count = count;
                best = hypothesis;
                // Standard RANSAC stopping rule: hypotheses needed to draw an all-inlier sample
                // with probability kConfidence at the current inlier ratio.
                const double w = static_cast<double>(count) / static_cast<double>(n);
                const double p_good = w * w * w;
                needed = p_good >= 1.0 ? 0.0 : std::log(1.0 - kConfidence) / std::log1p(-p_good);
            }
        }
        if (best_count >= 3) {
            const PlaneFit refined = fit_plane(points, best, params_.distance);
            const std::size_t refined_count = count_inliers(points, refined, params_.distance);
            if (refined_count >= best_count) {
                best = refined;
                best_count = refined_count;
            }
        }
    }
    report.add("ransac_iterations", iterations);
    report.add("plane_inliers", static_cast<double>(best_count));
    if (best_count < static_cast<std::size_t>(params_.min_inliers)) {
        report.add("plane_found", 0);
        return finite;
    }
    report.add("plane_found", 1);

    double side = 0.0;
    if (finite.has_sensor_origins()) {
        Eigen::Vector3d mean_origin = Eigen::Vector3d::Zero();
        for (const Eigen::Vector3d& o : finite.sensor_origins) mean_origin += o;
        mean_origin /= static_cast<double>(n);
        side = best.normal.dot(mean_origin) + best.offset;
    }
    if (side == 0.0) side = best.normal.z();
    if (side < 0.0) {
        best.normal = -best.normal;
        best.offset = -best.offset;
    }

    Plane plane;
    plane.normal = best.normal;
    plane.offset = best.offset;
    plane.inliers.reserve(best_count);
    std::vector<std::uint32_t> keep;
    keep.reserve(n - best_count);
    for (std::size_t i = 0; i < n; ++i) {
        if (std::abs(best.normal.dot(points[i]) + best.offset) <= params_.distance) {
            plane.inliers.push_back(points[i]);
        } else {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    require_points_left(kName, keep.size(), in.size(),
                        "every point is within distance = " + number_text(params_.distance) +
                            " m of the plane; lower distance");
    Cloud out = finite.subset(keep);
    out.support_plane = std::move(plane);
    return out;
}

}  // namespace fcgrasp
