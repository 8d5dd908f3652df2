// The analytic shapes of `fcgrasp sample`: every point on the surface with the exact inward
// normal (the implicit function's gradient), uniform by area (parts' shares and the
// ellipsoid's density checked against their areas), the same for the same seed.
#include <gtest/gtest.h>

#include <cmath>

#include "grasp/error.hpp"
#include "pipeline/sources/analytic.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kCount = 20000;

/// |share - expected| within 4 standard deviations of a binomial share of kCount draws.
void expect_share(double share, double expected, const char* what) {
    const double sd = std::sqrt(expected * (1 - expected) / kCount);
    EXPECT_NEAR(share, expected, 4 * sd) << what;
}

TEST(AnalyticShapes, EllipsoidPointsAndNormalsAreExactAndUniformByArea) {
    const EllipsoidParams e;
    const Eigen::Vector3d a(e.semi_axes_m[0], e.semi_axes_m[1], e.semi_axes_m[2]);
    const SurfacePoints s = sample_ellipsoid(e, kCount, 7);
    ASSERT_EQ(s.size(), static_cast<std::size_t>(kCount));
    int cap = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const Eigen::Vector3d& p = s.positions[i];
        EXPECT_NEAR(p.cwiseQuotient(a).squaredNorm(), 1.0, 1e-12);
        const Eigen::Vector3d grad = p.cwiseQuotient(a.cwiseProduct(a)).normalized();
        EXPECT_NEAR((s.normals[i] + grad).norm(), 0.0, 1e-12);  // inward: minus the gradient
        EXPECT_NEAR(s.normals[i].norm(), 1.0, 1e-12);
        cap += p.x() > 0.9 * a.x();
    }
    // The two caps |x| > 0.9a are a small share of the area (the sphere's would be 10%): an
    // unweighted map from the sphere would put 10% of the points there.
    // The cap's share of the area, by quadrature over the sphere's angles.
    double cap_area = 0.0, total = 0.0;
    const int nt = 800, np = 800;
    for (int it = 0; it < nt; ++it)
        for (int ip = 0; ip < np; ++ip) {
            const double t = kPi * (it + 0.5) / nt, f = 2 * kPi * (ip + 0.5) / np;
            const Eigen::Vector3d u(std::cos(t), std::sin(t) * std::cos(f),
                                    std::sin(t) * std::sin(f));
            const double dA = u.cwiseQuotient(a).norm() * std::sin(t);  // abc·|u/a| dΩ, abc aside
            total += dA;
            if (u.x() > 0.9) cap_area += dA;
        }
    expect_share(static_cast<double>(cap) / kCount, cap_area / total, "ellipsoid cap x > 0.9a");
}

TEST(AnalyticShapes, RoundedBoxPartsHoldTheirShareOfTheArea) {
    const RoundedBoxParams b;
    const Eigen::Vector3d h(b.half_extents_m[0], b.half_extents_m[1], b.half_extents_m[2]);
    const double r = b.radius_m;
    const SurfacePoints s = sample_rounded_box(b, kCount, 3);
    int faces = 0, corners = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const Eigen::Vector3d& p = s.positions[i];
        // Distance from the inner box is the radius; the outward normal points from the box's
        // nearest point to p.
        const Eigen::Vector3d nearest = p.cwiseMax(-h).cwiseMin(h);
        EXPECT_NEAR((p - nearest).norm(), r, 1e-12);
        EXPECT_NEAR((s.normals[i] + (p - nearest).normalized()).norm(), 0.0, 1e-12);
        const int outside = (p.array().abs() > h.array() + 1e-12).count();
        faces += outside == 1;
        corners += outside == 3;
    }
    const double face_area = 8 * (h.y() * h.z() + h.x() * h.z() + h.x() * h.y());
    const double total = face_area + 4 * kPi * r * h.sum() + 4 * kPi * r * r;
    expect_share(static_cast<double>(faces) / kCount, face_area / total, "faces");
    expect_share(static_cast<double>(corners) / kCount, 4 * kPi * r * r / total, "corners");
}

TEST(AnalyticShapes, BentTubeIsATubeAboutItsArcWithCaps) {
    const BentTubeParams t;
    const double R = t.bend_radius_m, r = t.tube_radius_m, bend = t.bend_deg * kPi / 180;
    const SurfacePoints s = sample_bent_tube(t, kCount, 5);
    int caps = 0, inner = 0, tube = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        const Eigen::Vector3d& p = s.positions[i];
        double phi = std::atan2(p.y(), p.x());
        if (phi < -1e-9) phi += 2 * kPi;
        // A cap lies beyond its end's plane (its angle outside [0, bend]); a tube point's
        // nearest centre-line point is the arc's at its own angle.
        const Eigen::Vector3d c0(R, 0, 0), c1(R * std::cos(bend), R * std::sin(bend), 0);
        Eigen::Vector3d c = R * Eigen::Vector3d(std::cos(phi), std::sin(phi), 0);
        if (phi >= 0 && phi <= bend) {
            ++tube;
            inner += std::hypot(p.x(), p.y()) < R;
        } else {
            c = (p - c0).norm() < (p - c1).norm() ? c0 : c1;
            ++caps;
        }
        EXPECT_NEAR((p - c).norm(), r, 1e-9) << i;
        EXPECT_NEAR((s.normals[i] + (p - c).normalized()).norm(), 0.0, 1e-9) << i;
    }
    const double tube_area = 2 * kPi * r * R * bend, cap_area = 4 * kPi * r * r;
    expect_share(static_cast<double>(caps) / kCount, cap_area / (tube_area + cap_area), "caps");
    // On the tube the inner half (cos ψ < 0) has area 2πrRφ/2 − 2r²φ of 2πrRφ.
    const double inner_share = 0.5 - r / (kPi * R);
    EXPECT_NEAR(static_cast<double>(inner) / tube, inner_share,
                4 * std::sqrt(inner_share * (1 - inner_share) / tube));
}

TEST(AnalyticShapes, SameSeedSamePointsAndBadParametersNameTheirField) {
    EXPECT_EQ(sample_bent_tube({}, 50, 9).positions, sample_bent_tube({}, 50, 9).positions);
    EXPECT_NE(sample_bent_tube({}, 50, 9).positions, sample_bent_tube({}, 50, 10).positions);
    const auto subject = [](auto f) {
        try {
            f();
        } catch (const InputError& e) {
            return e.subject();
        }
        return std::string("no error");
    };
    EXPECT_EQ(subject([] { sample_ellipsoid({{0.1, 0.0, 0.1}}, 10, 1); }), "semi_axes_m[1]");
    EXPECT_EQ(subject([] { sample_rounded_box({{0.1, 0.1, 0.1}, -1.0}, 10, 1); }), "radius_m");
    BentTubeParams t;
    t.tube_radius_m = 0.1;
    EXPECT_EQ(subject([&] { sample_bent_tube(t, 10, 1); }), "bend_radius_m");
    t = {};
    t.bend_deg = 400;
    EXPECT_EQ(subject([&] { sample_bent_tube(t, 10, 1); }), "bend_deg");
    EXPECT_EQ(subject([] { sample_ellipsoid({}, 0, 1); }), "count");
}

}  // namespace
}  // namespace fcgrasp
