#include "grasp/set_bound.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "grasp/epsilon.hpp"
#include "grasp/error.hpp"
#include "grasp/numeric.hpp"

namespace fcgrasp {

namespace {

using Direction = std::array<double, 6>;

/// D of SetBound's doc: 26 torques, 26 forces, 36 force axis + torque axis, each of unit length.
const std::array<Direction, SetBound::kDirections>& directions() {
    static const std::array<Direction, SetBound::kDirections> kD = [] {
        std::array<Direction, SetBound::kDirections> d{};
        std::size_t k = 0;
        for (int part = 0; part < 2; ++part)  // 0: torque, 1: force
            for (int x = -1; x <= 1; ++x)
                for (int y = -1; y <= 1; ++y)
                    for (int z = -1; z <= 1; ++z) {
                        if (!(x || y || z)) continue;
                        const double n = std::sqrt(double(x * x + y * y + z * z));
                        Direction u{};
                        const int o = part == 0 ? 3 : 0;
                        u[o] = x / n, u[o + 1] = y / n, u[o + 2] = z / n;
                        d[k++] = u;
                    }
        for (int f = 0; f < 6; ++f)
            for (int t = 0; t < 6; ++t) {
                Direction u{};
                u[f / 2] = (f % 2 ? -1.0 : 1.0) / std::sqrt(2.0);
                u[3 + t / 2] = (t % 2 ? -1.0 : 1.0) / std::sqrt(2.0);
                d[k++] = u;
            }
        return d;
    }();
    return kD;
}

}  // namespace

SetBound::SetBound(const SurfacePoints& points, const WrenchFrame& frame, double half_angle_deg,
                   std::vector<std::uint8_t> usable, std::vector<std::uint8_t> observed,
                   double inferred_weight, int min_observed_contacts)
    : usable_(std::move(usable)),
      observed_(std::move(observed)),
      inferred_weight_(inferred_weight),
      min_observed_(min_observed_contacts),
      frame_(frame) {
    const std::size_t n = points.size();
    if ((!usable_.empty() && usable_.size() != n) || (!observed_.empty() && observed_.size() != n))
        throw InputError("set_bound", "needs one usable and one observed mark per point");
    if (!(frame.length > 0.0)) throw InputError("frame", "length must be > 0");
    const double theta = half_angle_deg * detail::kPi / 180.0;
    const double c = std::cos(theta), s = std::sin(theta);
    cos_theta_ = c, sin_theta_ = s;
    arms_.resize(3 * n), units_.resize(3 * n);
    const auto& D = directions();
    support_.resize(n * kDirections);
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d a = (points.positions[i] - frame.center) / frame.length;
        const double nn = points.normals[i].norm();
        const Eigen::Vector3d u =
            nn > 0.0 ? Eigen::Vector3d(points.normals[i] / nn) : Eigen::Vector3d::Zero();
        const double arm[3] = {a.x(), a.y(), a.z()}, unit[3] = {u.x(), u.y(), u.z()};
        std::copy(arm, arm + 3, arms_.begin() + 3 * i);
        std::copy(unit, unit + 3, units_.begin() + 3 * i);
        for (int k = 0; k < kDirections; ++k) {
            // Rounded up by a relative 1e-12 (and 1e-15): the bound must not fall below a grasp's
            // ε by round-off.
            const double h = detail::circular_contact_support(arm, unit, c, s, D[k].data());
            support_[i * kDirections + k] = h + 1e-12 * std::abs(h) + 1e-15;
        }
    }
}

double SetBound::operator()(const std::uint32_t* members, std::size_t count,
                            const Eigen::Vector3d* centre) const {
    std::array<double, kDirections> best;
    best.fill(-std::numeric_limits<double>::infinity());
    // The centre's 26 torque axes (SetBound's doc), as directions of wrench space.
    constexpr int kCentred = 26;
    std::array<Direction, kCentred> centred;
    std::array<double, kCentred> best_centred;
    best_centred.fill(-std::numeric_limits<double>::infinity());
    if (centre) {
        const Eigen::Vector3d ap = (*centre - frame_.center) / frame_.length;
        const auto& D = directions();
        for (int k = 0; k < kCentred; ++k) {
            const Eigen::Vector3d t(D[k][3], D[k][4], D[k][5]);  // the 26 pure torques come first
            const Eigen::Vector3d f = -t.cross(ap);
            const double norm = std::sqrt(1.0 + f.squaredNorm());
            centred[k] = {f.x() / norm, f.y() / norm, f.z() / norm,
                          t.x() / norm, t.y() / norm, t.z() / norm};
        }
    }
    std::size_t used = 0, observed = 0;
    for (std::size_t m = 0; m < count; ++m) {
        const std::uint32_t i = members[m];
        if (!usable_.empty() && !usable_[i]) continue;
        ++used;
        if (observed_.empty() || observed_[i]) ++observed;
        const double* h = support_.data() + std::size_t{i} * kDirections;
        for (int k = 0; k < kDirections; ++k) best[k] = std::max(best[k], h[k]);
        if (centre)
            for (int k = 0; k < kCentred; ++k) {
                const double v =
                    detail::circular_contact_support(arms_.data() + 3 * i, units_.data() + 3 * i,
                                                     cos_theta_, sin_theta_, centred[k].data());
                best_centred[k] = std::max(best_centred[k], v + 1e-12 * std::abs(v) + 1e-15);
            }
    }
    if (used < 4 || static_cast<int>(std::min<std::size_t>(observed, 4)) < min_observed_)
        return 0.0;
    double epsilon = *std::min_element(best.begin(), best.end());
    if (centre)
        epsilon = std::min(epsilon, *std::min_element(best_centred.begin(), best_centred.end()));
    epsilon = std::max(0.0, epsilon);
    const int inferred = 4 - static_cast<int>(std::min<std::size_t>(observed, 4));
    double weight = 1.0;  // as HandFilter::weight multiplies it
    for (int k = 0; k < inferred; ++k) weight *= inferred_weight_;
    return epsilon * weight;
}

}  // namespace fcgrasp
