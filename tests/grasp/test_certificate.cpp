// check_certificate on hand-built concurrent equilibria (Proposition 1).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "grasp/certificate.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

/// A grasp whose four lines of force meet at `point` with directions `v` (unit, positively
/// spanning or at least balanced by `lambda`), contacts at distances `d` from the point, and
/// normals tilted 5° away from their v about a fixed axis.
struct Built {
    SurfacePoints points;
    Certificate certificate;
};

const ContactIndices kQuad{0, 1, 2, 3};

Built build(const Eigen::Vector3d& point, const std::vector<Eigen::Vector3d>& v,
            const Eigen::Vector4d& lambda) {
    const double d[4] = {0.03, 0.05, 0.08, 0.11};
    Built b;
    for (int i = 0; i < 4; ++i) {
        b.points.positions.push_back(point - d[i] * v[i]);
        // Rotate v_i by 5° about an axis orthogonal to it (a fixed axis, made orthogonal to v_i).
        Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.8, 0.5).cross(v[i]).normalized();
        b.points.normals.push_back(Eigen::AngleAxisd(5.0 * kDegToRad, axis) * v[i]);
    }
    b.certificate.point = point;
    b.certificate.lambda = lambda;
    return b;
}

std::vector<Eigen::Vector3d> tetrahedron() {
    return {Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -1, -1).normalized(),
            Eigen::Vector3d(-1, 1, -1).normalized(), Eigen::Vector3d(-1, -1, 1).normalized()};
}

/// An irregular positively spanning 4-set, rotated off the axes.
std::vector<Eigen::Vector3d> irregular() {
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
         Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    return {r * Eigen::Vector3d(0.9, 0.2, 0.4).normalized(),
            r * Eigen::Vector3d(-0.5, 0.8, -0.1).normalized(),
            r * Eigen::Vector3d(-0.3, -0.7, 0.6).normalized(),
            r * Eigen::Vector3d(0.1, -0.2, -1.0).normalized()};
}

Eigen::Vector4d lambda_of(const std::vector<Eigen::Vector3d>& v) {
    Eigen::Vector4d lambda;
    EXPECT_TRUE(positively_spanning_4(v[0], v[1], v[2], v[3], &lambda));
    return lambda;
}

const double kCos10 = std::cos(10.0 * kDegToRad);

TEST(CheckCertificate, AcceptsAConcurrentEquilibriumAtTheOrigin) {
    const auto v = tetrahedron();
    const Built b = build(Eigen::Vector3d::Zero(), v, lambda_of(v));
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, AcceptsAnIrregularEquilibriumAwayFromTheOrigin) {
    const auto v = irregular();
    const Built b = build(Eigen::Vector3d(0.2, -0.1, 0.35), v, lambda_of(v));
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, AcceptsNormalsOnEitherSideOfTheDoubleCone) {
    // The lines are double sided: flipping a contact to the far side of p along its own line (so
    // p - s reverses) while keeping its normal keeps the same v_i and still certifies.
    const auto v = tetrahedron();
    Built b = build(Eigen::Vector3d::Zero(), v, lambda_of(v));
    b.points.positions[2] = b.certificate.point + 0.07 * v[2];
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, RejectsANonPositiveLambda) {
    const auto v = tetrahedron();
    for (int i = 0; i < 4; ++i) {
        for (const double bad : {0.0, -0.25}) {
            Built b = build(Eigen::Vector3d::Zero(), v, lambda_of(v));
            b.certificate.lambda[i] = bad;
            EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10))
                << "lambda[" << i << "] = " << bad;
        }
    }
}

TEST(CheckCertificate, RejectsAMovedPointThroughTheResidual) {
    const auto v = irregular();
    const Eigen::Vector3d p(0.2, -0.1, 0.35);
    Built b = build(p, v, lambda_of(v));
    // 1 mm off: every direction stays within 10° of its normal (contacts are >= 3 cm away, and
    // the normals are only 5° off), but the four lines no longer meet at the point with this λ.
    b.certificate.point = p + Eigen::Vector3d(0.001, 0.0005, -0.0008);
    for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d w = (b.certificate.point - b.points.positions[i]).normalized();
        ASSERT_GT(w.dot(b.points.normals[i]), kCos10) << "the test's premise: v_" << i;
    }
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
    // A tiny move, well inside the 1e-9 residual tolerance, still certifies.
    b.certificate.point = p + Eigen::Vector3d(1e-13, 0.0, 0.0);
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, RejectsADirectionOutsideItsCone) {
    // The normals are 5° off their lines: fine for θ = 10° and 5.5°, not for θ = 4°.
    const auto v = tetrahedron();
    const Built b = build(Eigen::Vector3d::Zero(), v, lambda_of(v));
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, std::cos(5.5 * kDegToRad)));
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, std::cos(4.0 * kDegToRad)));
    // One normal alone tilted out of its 10° cone.
    Built one = b;
    const Eigen::Vector3d axis = v[1].cross(Eigen::Vector3d::UnitZ()).normalized();
    one.points.normals[1] = Eigen::AngleAxisd(12.0 * kDegToRad, axis) * v[1];
    EXPECT_FALSE(check_certificate(one.points, kQuad, one.certificate, kCos10));
}

TEST(CheckCertificate, RejectsCoplanarContacts) {
    // ±e1, ±e2 balance with λ = 1/4 each (residual exactly 0), every normal is 5° off its line,
    // but the four contacts lie in the plane z = 0: not force closure.
    const std::vector<Eigen::Vector3d> v{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                         Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};
    Built b = build(Eigen::Vector3d::Zero(), v, Eigen::Vector4d::Constant(0.25));
    // The other conditions hold, so only the coplanarity of the contacts can reject it.
    Eigen::Vector3d residual = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) residual += 0.25 * (b.certificate.point - b.points.positions[i]).normalized();
    ASSERT_LT(residual.norm(), 1e-15);
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, RejectsAContactAtThePoint) {
    const auto v = tetrahedron();
    Built b = build(Eigen::Vector3d::Zero(), v, lambda_of(v));
    b.points.positions[3] = b.certificate.point;
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, UsesTheGivenIndices) {
    // The same grasp stored at other positions of a larger point set.
    const auto v = irregular();
    const Built b = build(Eigen::Vector3d(0.2, -0.1, 0.35), v, lambda_of(v));
    SurfacePoints big;
    for (int i = 0; i < 10; ++i) {
        big.positions.push_back(Eigen::Vector3d(i, 2 * i, 3 * i));
        big.normals.push_back(Eigen::Vector3d::UnitZ());
    }
    const ContactIndices at{1, 4, 6, 9};
    for (int i = 0; i < 4; ++i) {
        big.positions[at[i]] = b.points.positions[i];
        big.normals[at[i]] = b.points.normals[i];
    }
    EXPECT_TRUE(check_certificate(big, at, b.certificate, kCos10));
    EXPECT_FALSE(check_certificate(big, ContactIndices{0, 4, 6, 9}, b.certificate, kCos10));
}

}  // namespace
}  // namespace fcgrasp
