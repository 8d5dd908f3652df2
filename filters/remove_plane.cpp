#include "filters/remove_plane.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

constexpr double kConfidence = 0.99;
// Hypotheses are scored on at most this many points drawn once per run (the preemptive scoring
// of R-RANSAC); the inlier ratio is then known to about 0.4 %, and the winner is refit and
// counted on every point.
constexpr std::size_t kScoringPoints = 16384;
constexpr std::size_t kGrain = 8192;

struct PlaneFit {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
    bool holds(const Eigen::Vector3d& p, double distance) const {
        return std::abs(normal.dot(p) + offset) <= distance;
    }
};

// The inlier test on float32 points (the distance error is about 1e-7 of the coordinates).
struct PlaneTest {
    Eigen::Vector3f normal;
    float offset, distance;
    PlaneTest(const PlaneFit& f, double d)
        : normal(f.normal.cast<float>()),
          offset(static_cast<float>(f.offset)),
          distance(static_cast<float>(d)) {}
    bool operator()(const Eigen::Vector3f& p) const {
        return std::abs(normal.dot(p) + offset) <= distance;
    }
};

// Sums over a plane's inliers relative to a reference point (for a well-conditioned covariance).
struct Moments {
    std::size_t count = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
};

Moments inlier_moments(const std::vector<Eigen::Vector3f>& positions, const PlaneFit& plane,
                       double distance, const Eigen::Vector3d& reference) {
    const PlaneTest holds(plane, distance);
    // Deterministic reduction, so a seed gives bitwise the same plane on every run.
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, positions.size(), kGrain), Moments{},
        [&](const tbb::blocked_range<std::size_t>& range, Moments m) {
            for (std::size_t j = range.begin(); j != range.end(); ++j) {
                const Eigen::Vector3f& p = positions[j];
                if (!holds(p)) continue;
                const Eigen::Vector3d d = p.cast<double>() - reference;
                ++m.count;
                m.sum += d;
                m.outer += d * d.transpose();
            }
            return m;
        },
        [](Moments a, const Moments& b) {
            a.count += b.count;
            a.sum += b.sum;
            a.outer += b.outer;
            return a;
        },
        tbb::simple_partitioner());
}

// Total least squares: the normal is the eigenvector of the smallest covariance eigenvalue.
PlaneFit fit_plane(const Moments& m, const Eigen::Vector3d& reference) {
    const double k = static_cast<double>(m.count);
    const Eigen::Vector3d mean = m.sum / k;
    const Eigen::Matrix3d covariance = m.outer - k * mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    PlaneFit fit;
    fit.normal = solver.eigenvectors().col(0).normalized();
    fit.offset = -fit.normal.dot(reference + mean);
    return fit;
}

/// Splits the points into the plane's inliers (copied) and the indices of the others.
void classify(const std::vector<Eigen::Vector3f>& positions, const PlaneFit& plane, double distance,
              std::vector<Eigen::Vector3f>& inliers, std::vector<std::uint32_t>& others) {
    const PlaneTest holds(plane, distance);
    inliers.clear();
    others.clear();
    for (std::uint32_t i = 0; i < positions.size(); ++i) {
        if (holds(positions[i])) {
            inliers.push_back(positions[i]);
        } else {
            others.push_back(i);
        }
    }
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

StageContract RemovePlane::contract() const {
    StageContract c;
    c.adds = kContextSupportPlane;
    c.selects = true;
    return c;
}

RemovePlane::RemovePlane(const Params& p) : params_(p) { params_.validate(); }

StageOutput RemovePlane::compute(const Cloud& in, PipelineContext& context,
                                 StageReport& report) const {
    const std::vector<Eigen::Vector3f>& positions = in.positions;
    const std::size_t n = positions.size();
    const double distance = params_.distance;

    // The scoring points: every point when there are few, else a seeded draw (sorted for
    // locality; repeats are harmless).
    std::vector<Eigen::Vector3d> scoring;
    if (n <= kScoringPoints) {
        scoring.reserve(n);
        for (const Eigen::Vector3f& p : positions) scoring.push_back(p.cast<double>());
    } else {
        std::mt19937_64 draw(params_.seed ^ 0x5eed5c0e1234abcdull);
        std::vector<std::uint32_t> picks(kScoringPoints);
        for (std::uint32_t& j : picks) j = static_cast<std::uint32_t>(uniform_below(draw, n));
        std::sort(picks.begin(), picks.end());
        scoring.reserve(kScoringPoints);
        for (const std::uint32_t j : picks) scoring.push_back(positions[j].cast<double>());
    }
    const std::size_t m = scoring.size();

    PlaneFit best;
    Eigen::Vector3d best_point = Eigen::Vector3d::Zero();  // on the plane, near its inliers
    std::size_t best_score = 0;
    int iterations = 0;
    if (m >= 3) {
        std::mt19937_64 rng(params_.seed);
        double needed = static_cast<double>(params_.max_iterations);
        while (iterations < params_.max_iterations && iterations < needed) {
            ++iterations;
            const std::uint64_t a = uniform_below(rng, m);
            std::uint64_t b = uniform_below(rng, m - 1);
            if (b >= a) ++b;
            std::uint64_t c = uniform_below(rng, m - 2);
            // Map c onto [0, m) \ {a, b} by skipping the two taken indices in ascending order.
            if (c >= std::min(a, b)) ++c;
            if (c >= std::max(a, b)) ++c;
            const Eigen::Vector3d cross = (scoring[b] - scoring[a]).cross(scoring[c] - scoring[a]);
            const double length = cross.norm();
            if (!(length > 0.0)) continue;
            PlaneFit hypothesis;
            hypothesis.normal = cross / length;
            hypothesis.offset = -hypothesis.normal.dot(scoring[a]);
            std::size_t score = 0;
            for (const Eigen::Vector3d& p : scoring) score += hypothesis.holds(p, distance);
            if (score > best_score) {
                best_score = score;
                best = hypothesis;
                best_point = scoring[a];
                // Standard RANSAC stopping rule: hypotheses needed to draw an all-inlier sample
                // with probability kConfidence at the current inlier ratio.
                const double w = static_cast<double>(score) / static_cast<double>(m);
                const double p_good = w * w * w;
                needed = p_good >= 1.0 ? 0.0 : std::log(1.0 - kConfidence) / std::log1p(-p_good);
            }
        }
    }
    std::size_t best_count = 0;
    std::vector<Eigen::Vector3f> inliers;
    std::vector<std::uint32_t> keep;
    if (best_score >= 3) {
        // Refit on every inlier of the winner; keep the refit unless it holds fewer points.
        const Moments moments = inlier_moments(positions, best, distance, best_point);
        best_count = moments.count;
        if (best_count >= 3) {
            const PlaneFit refined = fit_plane(moments, best_point);
            // One pass both counts the refit's inliers and splits the points.
            classify(positions, refined, distance, inliers, keep);
            if (inliers.size() >= best_count) {
                best = refined;
                best_count = inliers.size();
            } else {
                classify(positions, best, distance, inliers, keep);
            }
        } else {
            classify(positions, best, distance, inliers, keep);
        }
    }
    report.add("ransac_iterations", iterations);
    report.add("plane_inliers", static_cast<double>(best_count));
    if (best_count < static_cast<std::size_t>(params_.min_inliers)) {
        report.add("plane_found", 0);
        std::vector<std::uint32_t> all(n);
        for (std::uint32_t i = 0; i < n; ++i) all[i] = i;
        return StageOutput::selection(std::move(all));
    }
    report.add("plane_found", 1);

    double side = 0.0;
    if (in.has_sensors()) {
        // The mean over the points of their sensor's position.
        std::vector<std::size_t> seen(in.sensors.size(), 0);
        if (in.sensor_ids.empty()) {
            seen[0] = n;
        } else {
            for (const std::uint16_t id : in.sensor_ids) ++seen[id];
        }
        Eigen::Vector3d mean_origin = Eigen::Vector3d::Zero();
        for (std::size_t s = 0; s < seen.size(); ++s)
            mean_origin += static_cast<double>(seen[s]) * in.sensors[s].origin();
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
    plane.inliers = std::move(inliers);
    require_points_left(kName, keep.size(), in.size(),
                        "every point is within distance = " + number_text(distance) +
                            " m of the plane; lower distance");
    context.support_plane = std::move(plane);
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
