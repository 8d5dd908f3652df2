#include "pipeline/sources/analytic.hpp"

#include <cmath>
#include <random>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// From the raw 53 high bits, as sample_torus does: the same points with every standard library.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// A uniform direction on the unit sphere (Marsaglia 1972: a uniform point of the unit disc).
Eigen::Vector3d unit_direction(std::mt19937_64& rng) {
    for (;;) {
        const double u = 2.0 * uniform01(rng) - 1.0, v = 2.0 * uniform01(rng) - 1.0;
        const double s = u * u + v * v;
        if (s >= 1.0 || s == 0.0) continue;
        const double k = 2.0 * std::sqrt(1.0 - s);
        return {u * k, v * k, 1.0 - 2.0 * s};
    }
}

void require_positive(const std::string& name, double v) {
    if (!std::isfinite(v) || !(v > 0.0))
        throw InputError(name, "= " + number_text(v) + " must be a finite number > 0");
}

void require_count(int count) {
    if (count < 1) throw InputError("count", "= " + std::to_string(count) + " must be >= 1");
}

void add(SurfacePoints& out, const Eigen::Vector3d& p, const Eigen::Vector3d& outward) {
    out.positions.push_back(p);
    out.normals.push_back(-outward.normalized());
}

/// Index of the part an area-weighted draw falls in.
template <std::size_t N>
std::size_t pick(const std::array<double, N>& areas, double total, double u) {
    double acc = 0.0;
    for (std::size_t i = 0; i + 1 < N; ++i) {
        acc += areas[i];
        if (u * total < acc) return i;
    }
    return N - 1;
}

}  // namespace

void EllipsoidParams::validate() const {
    for (int i = 0; i < 3; ++i)
        require_positive("semi_axes_m[" + std::to_string(i) + "]", semi_axes_m[i]);
}

void RoundedBoxParams::validate() const {
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(half_extents_m[i]) || half_extents_m[i] < 0.0)
            throw InputError(
                "half_extents_m[" + std::to_string(i) + "]",
                "= " + number_text(half_extents_m[i]) + " must be a finite number >= 0");
    require_positive("radius_m", radius_m);
}

void BentTubeParams::validate() const {
    require_positive("tube_radius_m", tube_radius_m);
    require_positive("bend_radius_m", bend_radius_m);
    if (!(bend_radius_m > tube_radius_m))
        throw InputError("bend_radius_m",
                         "= " + number_text(bend_radius_m) +
                             " must be greater than tube_radius_m = " + number_text(tube_radius_m) +
                             " (else the tube self-intersects)");
    if (!std::isfinite(bend_deg) || !(bend_deg > 0.0) || bend_deg > 300.0)
        throw InputError("bend_deg", "= " + number_text(bend_deg) +
                                         " must be in (0, 300] degrees (the caps must not meet)");
}

SurfacePoints sample_ellipsoid(const EllipsoidParams& params, int count, std::uint64_t seed) {
    params.validate();
    require_count(count);
    const Eigen::Vector3d a(params.semi_axes_m[0], params.semi_axes_m[1], params.semi_axes_m[2]);
    const Eigen::Vector3d inv2 = a.cwiseProduct(a).cwiseInverse();
    // The map u -> a∘u from the unit sphere scales area by abc·|u ∘ (1/a)|, at most abc / min a:
    // directions are accepted with that weight, so the points are uniform by area.
    const double max_weight = 1.0 / a.minCoeff();
    std::mt19937_64 rng(seed);
    SurfacePoints out;
    while (out.size() < static_cast<std::size_t>(count)) {
        const Eigen::Vector3d u = unit_direction(rng);
        const double w = u.cwiseQuotient(a).norm();
        if (uniform01(rng) * max_weight >= w) continue;
        const Eigen::Vector3d p = a.cwiseProduct(u);
        add(out, p, p.cwiseProduct(inv2));  // the gradient of the implicit function
    }
    return out;
}

SurfacePoints sample_rounded_box(const RoundedBoxParams& params, int count, std::uint64_t seed) {
    params.validate();
    require_count(count);
    const Eigen::Vector3d h(params.half_extents_m[0], params.half_extents_m[1],
                            params.half_extents_m[2]);
    const double r = params.radius_m;
    // Parts: the faces normal to x, y and z (both signs), the quarter cylinders along x, y and z
    // (4 each), the 8 eighth spheres.
    const std::array<double, 7> areas = {
        8 * h.y() * h.z(),   8 * h.x() * h.z(),   8 * h.x() * h.y(), 4 * kPi * r * h.x(),
        4 * kPi * r * h.y(), 4 * kPi * r * h.z(), 4 * kPi * r * r};
    double total = 0.0;
    for (double x : areas) total += x;
    std::mt19937_64 rng(seed);
    SurfacePoints out;
    const auto sign = [&] { return uniform01(rng) < 0.5 ? -1.0 : 1.0; };
    for (int i = 0; i < count; ++i) {
        const std::size_t part = pick(areas, total, uniform01(rng));
        Eigen::Vector3d p, n;
        if (part < 3) {  // a face normal to axis `part`
            const int k = static_cast<int>(part);
            n = Eigen::Vector3d::Zero();
            n[k] = sign();
            for (int j = 0; j < 3; ++j) p[j] = (2.0 * uniform01(rng) - 1.0) * h[j];
            p[k] = n[k] * (h[k] + r);
        } else if (part < 6) {  // a quarter cylinder along axis k, in the quadrant (s1, s2)
            const int k = static_cast<int>(part) - 3, j1 = (k + 1) % 3, j2 = (k + 2) % 3;
            const double s1 = sign(), s2 = sign(), t = 0.5 * kPi * uniform01(rng);
            n = Eigen::Vector3d::Zero();
            n[j1] = s1 * std::cos(t);
            n[j2] = s2 * std::sin(t);
            p[k] = (2.0 * uniform01(rng) - 1.0) * h[k];
            p[j1] = s1 * h[j1] + r * n[j1];
            p[j2] = s2 * h[j2] + r * n[j2];
        } else {  // an eighth sphere: the corner of the octant its direction points into
            n = unit_direction(rng);
            p = h.cwiseProduct(n.cwiseSign()) + r * n;
        }
        add(out, p, n);
    }
    return out;
}

SurfacePoints sample_bent_tube(const BentTubeParams& params, int count, std::uint64_t seed) {
    params.validate();
    require_count(count);
    const double R = params.bend_radius_m, r = params.tube_radius_m;
    const double bend = params.bend_deg * kPi / 180.0;
    // The tube's area element is r (R + r cos ψ) dφ dψ, so ψ is drawn by rejection against
    // R + r, as on the torus; the tube's area is 2π r R · bend, each cap's 2π r².
    const std::array<double, 3> areas = {2 * kPi * r * R * bend, 2 * kPi * r * r, 2 * kPi * r * r};
    const double total = areas[0] + areas[1] + areas[2];
    std::mt19937_64 rng(seed);
    SurfacePoints out;
    const auto centre = [&](double phi) {
        return Eigen::Vector3d(R * std::cos(phi), R * std::sin(phi), 0.0);
    };
    const auto tangent = [](double phi) {
        return Eigen::Vector3d(-std::sin(phi), std::cos(phi), 0.0);
    };
    for (int i = 0; i < count; ++i) {
        const std::size_t part = pick(areas, total, uniform01(rng));
        if (part == 0) {
            const double phi = bend * uniform01(rng);
            double psi = 0.0;
            do {
                psi = 2.0 * kPi * uniform01(rng);
            } while (uniform01(rng) * (R + r) >= R + r * std::cos(psi));
            const Eigen::Vector3d radial(std::cos(phi), std::sin(phi), 0.0);
            const Eigen::Vector3d n =
                std::cos(psi) * radial + std::sin(psi) * Eigen::Vector3d::UnitZ();
            add(out, centre(phi) + r * n, n);
        } else {  // a hemisphere facing away from the tube at its end
            const double phi = part == 1 ? 0.0 : bend;
            const Eigen::Vector3d away = part == 1 ? -tangent(phi) : tangent(phi);
            Eigen::Vector3d n = unit_direction(rng);
            if (n.dot(away) < 0.0) n -= 2.0 * n.dot(away) * away;  // the mirror image
            add(out, centre(phi) + r * n, n);
        }
    }
    return out;
}

}  // namespace fcgrasp
