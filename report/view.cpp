#include "report/view.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Sign-fixes `v` so that its largest component is positive (a reproducible eigenvector).
Eigen::Vector3d canonical(Eigen::Vector3d v) {
    Eigen::Index i = 0;
    v.cwiseAbs().maxCoeff(&i);
    return v(i) < 0 ? Eigen::Vector3d(-v) : v;
}

}  // namespace

Eigen::Matrix3d view_rotation(const std::vector<Eigen::Vector3d>& points, double tilt_deg,
                              double turn_deg) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    // Eigenvalues ascending: the largest axis across the (landscape) panel, the middle one up.
    const Eigen::Vector3d right = canonical(eig.eigenvectors().col(2));
    const Eigen::Vector3d up = canonical(eig.eigenvectors().col(1));
    const Eigen::Vector3d toward = right.cross(up).normalized();
    const double el = tilt_deg * kPi / 180.0;
    const double az = turn_deg * kPi / 180.0;
    // Tilt the camera towards `up`, then turn it about the new up.
    const Eigen::Vector3d toward1 = std::cos(el) * toward + std::sin(el) * up;
    const Eigen::Vector3d up1 = std::cos(el) * up - std::sin(el) * toward;
    const Eigen::Vector3d toward2 = std::cos(az) * toward1 + std::sin(az) * right;
    const Eigen::Vector3d right2 = std::cos(az) * right - std::sin(az) * toward1;
    Eigen::Matrix3d R;
    R.row(0) = right2.transpose();
    R.row(1) = up1.transpose();
    R.row(2) = toward2.transpose();
    return R;
}

View fit_view(const Eigen::Matrix3d& R_view_world, const std::vector<Eigen::Vector3d>& fit,
              const Eigen::Vector3d& depth_centre_world, const ViewFrame& frame) {
    Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
    for (const auto& p : fit) {
        const Eigen::Vector2d q = (R_view_world * p).head<2>();
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
    }
    const Eigen::Vector2d extent = (hi - lo).cwiseMax(1e-9);
    const double free_w = frame.width_px - 2.0 * frame.margin_px;
    const double free_h = frame.height_px - frame.top_px - frame.margin_px;
    View view;
    view.R_view_world = R_view_world;
    view.scale = frame.supersample * std::min(free_w / extent.x(), free_h / extent.y());
    const Eigen::Vector2d mid = (lo + hi) / 2.0;
    view.centre_world = R_view_world.transpose() *
                        Eigen::Vector3d(mid.x(), mid.y(), (R_view_world * depth_centre_world).z());
    view.cx = frame.supersample * frame.width_px / 2.0;
    view.cy = frame.supersample * (frame.top_px + free_h / 2.0);
    return view;
}

double median_spacing(const std::vector<Eigen::Vector3d>& points) {
    const std::size_t n = points.size();
    const std::size_t stride = std::max<std::size_t>(1, n / 400);
    std::vector<double> d;
    for (std::size_t i = 0; i < n; i += stride) {
        double best = kInf;
        for (std::size_t j = 0; j < n; ++j)
            if (j != i) best = std::min(best, (points[j] - points[i]).squaredNorm());
        if (std::isfinite(best) && best > 0.0) d.push_back(std::sqrt(best));
    }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

}  // namespace fcgrasp
