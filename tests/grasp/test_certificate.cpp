// check_certificate and certificate_coefficients on hand-built concurrent equilibria
// (Proposition 1), and the search's margin (certificate_cos_half_angle) against the exact test.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "grasp/certificate.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
const double kCos10 = std::cos(10.0 * kDegToRad);
const ContactIndices kQuad{0, 1, 2, 3};

/// Four contacts whose lines of force meet at `point`: contact i at s_i = p - d_i v_i with
/// different distances d_i, and its normal n_i = v_i rotated by `tilt_deg` about an axis
/// orthogonal to v_i.
struct Built {
    SurfacePoints points;
    Certificate certificate;
};

Built build(const Eigen::Vector3d& point, const std::vector<Eigen::Vector3d>& v,
            double tilt_deg = 5.0) {
    const double d[4] = {0.03, 0.05, 0.08, 0.11};
    Built b;
    for (int i = 0; i < 4; ++i) {
        b.points.positions.push_back(point - d[i] * v[i]);
        const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.8, 0.5).cross(v[i]).normalized();
        b.points.normals.push_back(Eigen::AngleAxisd(tilt_deg * kDegToRad, axis) * v[i]);
    }
    b.certificate.point = point;
    return b;
}

std::vector<Eigen::Vector3d> tetrahedron() {
    return {Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -1, -1).normalized(),
            Eigen::Vector3d(-1, 1, -1).normalized(), Eigen::Vector3d(-1, -1, 1).normalized()};
}

/// An irregular positively spanning 4-set, rotated off the axes.
std::vector<Eigen::Vector3d> irregular() {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                               Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    return {r * Eigen::Vector3d(0.9, 0.2, 0.4).normalized(),
            r * Eigen::Vector3d(-0.5, 0.8, -0.1).normalized(),
            r * Eigen::Vector3d(-0.3, -0.7, 0.6).normalized(),
            r * Eigen::Vector3d(0.1, -0.2, -1.0).normalized()};
}

Eigen::Vector4d lambda_of(const std::vector<Eigen::Vector3d>& v) {
    Eigen::Vector4d lambda = Eigen::Vector4d::Zero();
    EXPECT_TRUE(positively_spanning_4(v[0], v[1], v[2], v[3], &lambda));
    return lambda;
}

TEST(CheckCertificate, AcceptsAConcurrentEquilibriumAtTheOrigin) {
    const auto v = tetrahedron();
    const Built b = build(Eigen::Vector3d::Zero(), v);
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, CoefficientsAreThoseOfTheForceDirections) {
    for (const auto& v : {tetrahedron(), irregular()}) {
        const Built b = build(Eigen::Vector3d(0.2, -0.1, 0.35), v);
        const auto lambda = certificate_coefficients(b.points, kQuad, b.certificate, kCos10);
        ASSERT_TRUE(lambda.has_value());
        EXPECT_NEAR(lambda->sum(), 1.0, 1e-12);
        EXPECT_GT(lambda->minCoeff(), 0.0);
        EXPECT_TRUE(lambda->isApprox(lambda_of(v), 1e-12)) << lambda->transpose();
        Eigen::Vector3d residual = Eigen::Vector3d::Zero();
        for (int i = 0; i < 4; ++i) residual += (*lambda)[i] * v[i];
        EXPECT_LT(residual.norm(), 1e-12);
    }
}

TEST(CheckCertificate, AcceptsAnIrregularEquilibriumAwayFromTheOrigin) {
    const Built b = build(Eigen::Vector3d(0.2, -0.1, 0.35), irregular());
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, AcceptsAContactOnTheFarSideOfTheDoubleCone) {
    // Moving contact 2 to the other side of p along its own line reverses p - s_2; with its normal
    // unchanged, v_2 (oriented along the normal) is the same, so the equilibrium still holds.
    const auto v = tetrahedron();
    Built b = build(Eigen::Vector3d::Zero(), v);
    b.points.positions[2] = b.certificate.point + 0.07 * v[2];
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, RejectsDirectionsWithANonPositiveLambda) {
    // v_0 replaced by a direction in the open half-space u·x > 0, u = -(1,1,1), that already holds
    // the other three: the null vector of the four directions has mixed signs.
    auto v = tetrahedron();
    v[0] = Eigen::Vector3d(-1.0, -1.0, 0.5).normalized();
    const Built b = build(Eigen::Vector3d::Zero(), v);
    EXPECT_FALSE(certificate_coefficients(b.points, kQuad, b.certificate, kCos10).has_value());
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
    // On the boundary of that half-space: λ_0 = 0, which is not > 0 either.
    v[0] = Eigen::Vector3d(1.0, -1.0, 0.0).normalized();
    const Built edge = build(Eigen::Vector3d::Zero(), v);
    EXPECT_FALSE(check_certificate(edge.points, kQuad, edge.certificate, kCos10));
}

TEST(CheckCertificate, AMovedPointIsRecheckedFromThePointsAlone) {
    // λ is not stored: it follows from the point. 1 mm off, every direction is still within 10° of
    // its normal (contacts are >= 3 cm away, normals 5° off), and the four directions still
    // positively span, so the moved point certifies with its own λ, which differs from the old.
    const auto v = irregular();
    const Eigen::Vector3d p(0.2, -0.1, 0.35);
    Built b = build(p, v);
    b.certificate.point = p + Eigen::Vector3d(0.001, 0.0005, -0.0008);
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, kCos10));
    const auto moved = certificate_coefficients(b.points, kQuad, b.certificate, kCos10);
    ASSERT_TRUE(moved.has_value());
    EXPECT_FALSE(moved->isApprox(lambda_of(v), 1e-6));
    // 1 cm off takes some direction out of its 10° cone.
    b.certificate.point = p + Eigen::Vector3d(0.01, 0.005, -0.008);
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, RejectsADirectionOutsideItsCone) {
    // The normals are 5° off their lines: fine for θ = 10° and 5.5°, not for θ = 4°.
    const auto v = tetrahedron();
    const Built b = build(Eigen::Vector3d::Zero(), v);
    EXPECT_TRUE(check_certificate(b.points, kQuad, b.certificate, std::cos(5.5 * kDegToRad)));
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, std::cos(4.0 * kDegToRad)));
    EXPECT_FALSE(certificate_coefficients(b.points, kQuad, b.certificate, std::cos(4.0 * kDegToRad))
                     .has_value());
    // One normal alone tilted 12° out of its line.
    Built one = b;
    const Eigen::Vector3d axis = v[1].cross(Eigen::Vector3d::UnitZ()).normalized();
    one.points.normals[1] = Eigen::AngleAxisd(12.0 * kDegToRad, axis) * v[1];
    EXPECT_FALSE(check_certificate(one.points, kQuad, one.certificate, kCos10));
}

TEST(CheckCertificate, RejectsCoplanarContacts) {
    // ±e1, ±e2 balance with λ = 1/4 each and every normal is 5° off its line, but the four
    // contacts (and the point) lie in the plane z = 0: no force closure in R^3.
    const std::vector<Eigen::Vector3d> v{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                         Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};
    const Built b = build(Eigen::Vector3d::Zero(), v);
    Eigen::Vector3d residual = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i)
        residual += 0.25 * (b.certificate.point - b.points.positions[i]).normalized();
    ASSERT_LT(residual.norm(), 1e-15);
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
    EXPECT_FALSE(certificate_coefficients(b.points, kQuad, b.certificate, kCos10).has_value());
}

TEST(CheckCertificate, RejectsAContactAtThePoint) {
    Built b = build(Eigen::Vector3d::Zero(), tetrahedron());
    b.points.positions[3] = b.certificate.point;
    EXPECT_FALSE(check_certificate(b.points, kQuad, b.certificate, kCos10));
}

TEST(CheckCertificate, UsesTheGivenIndices) {
    // The same grasp stored at other positions of a larger point set.
    const Built b = build(Eigen::Vector3d(0.2, -0.1, 0.35), irregular());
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

TEST(CertificateHalfAngle, IsTheInnerCircularConeOfTheInscribedPolyhedralCone) {
    // The inscribed regular E-gon of a circle of radius tan θ has inradius tan θ · cos(π/E).
    // θ = 45°, E = 4: tan θ' = cos 45° = 1/√2, cos θ' = 1/√(1 + 1/2) = √(2/3).
    EXPECT_NEAR(certificate_cos_half_angle(45.0, 4), std::sqrt(2.0 / 3.0), 1e-15);
    // θ = 60°, E = 3: tan θ' = √3 / 2, cos θ' = 1/√(1 + 3/4) = √(4/7).
    EXPECT_NEAR(certificate_cos_half_angle(60.0, 3), std::sqrt(4.0 / 7.0), 1e-15);
    // The default, 16 edges: θ' = atan(tan 10° · cos 11.25°) = 9.8116227°.
    EXPECT_EQ(kCertificateConeEdges, 16);
    EXPECT_NEAR(std::acos(certificate_cos_half_angle(10.0)) / kDegToRad, 9.8116227, 1e-7);
    // More edges, a thinner margin: θ' grows towards θ.
    EXPECT_LT(certificate_cos_half_angle(10.0, 32), certificate_cos_half_angle(10.0, 16));
    EXPECT_GT(certificate_cos_half_angle(10.0, 32), kCos10);
}

TEST(CheckCertificate, RejectsADirectionBetweenTheMarginAndTheFrictionCone) {
    // Every normal 9.9° off its line of force: inside the 10° friction cone, outside θ' = 9.81°,
    // where the inscribed 16-edged cone of the exact test may not reach.
    const double cos_margin = certificate_cos_half_angle(10.0);
    for (const auto& v : {tetrahedron(), irregular()}) {
        const Built shell = build(Eigen::Vector3d(0.2, -0.1, 0.35), v, 9.9);
        EXPECT_TRUE(check_certificate(shell.points, kQuad, shell.certificate, kCos10));
        EXPECT_FALSE(check_certificate(shell.points, kQuad, shell.certificate, cos_margin));
        EXPECT_FALSE(certificate_coefficients(shell.points, kQuad, shell.certificate, cos_margin)
                         .has_value());
        // 9.7° is inside the margin.
        const Built inside = build(Eigen::Vector3d(0.2, -0.1, 0.35), v, 9.7);
        EXPECT_TRUE(check_certificate(inside.points, kQuad, inside.certificate, cos_margin));
    }
}

TEST(CheckCertificate, TheMarginRefusesACertificateThatFailsTheExactTest) {
    // Grasp 0 17 52 175 of a search without the margin (θ' = θ) on test_property's ellipsoid of
    // seed 6 with 200 points (D = 3, seed 6): its certificate is valid for the 10° cones, but the
    // direction of contact 3 is 9.97° off its normal, outside the inscribed 16-edged cone near the
    // middle of a face, and the exact test fails it. With 32 edges it passes.
    SurfacePoints s;
    s.positions = {{-0.047358721244578024, -0.025715503238794082, 0.063106758950836159},
                   {-0.0550936185100993, -0.017486550325183311, -0.061252441758943059},
                   {-0.002071865344132744, 0.025222599892329403, 0.078498752369750027},
                   {0.044980104415045179, -0.028347792260982236, -0.063098216157650489}};
    s.normals = {{0.52354670318983121, 0.44100664907905185, -0.72898009921199125},
                 {0.62112291221547888, 0.30582644926092811, 0.72157917850601505},
                 {0.022791987470047525, -0.43043261346195288, -0.90233491042709757},
                 {-0.49359549937929925, 0.4825747798684798, 0.72352267747969623}};
    Certificate c;
    c.point = {-0.0010727462087741363, 0.00026174570534629089, 0.0065652093805621918};
    const Eigen::Vector3d v3 = (c.point - s.positions[3]).normalized();
    EXPECT_NEAR(std::acos(v3.dot(s.normals[3])) / kDegToRad, 9.97189, 1e-5);

    EXPECT_TRUE(check_certificate(s, kQuad, c, kCos10));
    EXPECT_FALSE(check_certificate(s, kQuad, c, certificate_cos_half_angle(10.0)));
    const std::array<Eigen::Vector3d, 4> x{s.positions[0], s.positions[1], s.positions[2],
                                           s.positions[3]};
    const std::array<Eigen::Vector3d, 4> n{s.normals[0], s.normals[1], s.normals[2], s.normals[3]};
    ForceClosureParams fc;
    EXPECT_EQ(fc.cone_edges, kCertificateConeEdges);
    EXPECT_FALSE(test_force_closure(x, n, WrenchFrame::of(s), fc).force_closure);
    fc.cone_edges = 32;
    EXPECT_TRUE(test_force_closure(x, n, WrenchFrame::of(s), fc).force_closure);
}

}  // namespace
}  // namespace fcgrasp
