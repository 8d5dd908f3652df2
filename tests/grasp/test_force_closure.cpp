#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"

namespace fcgrasp {
namespace {

using Vec3 = Eigen::Vector3d;
using Wrench = Eigen::Matrix<double, 6, 1>;
using Contacts = std::array<Vec3, 4>;

constexpr double kPi = 3.14159265358979323846;

double rad(double degrees) { return degrees * kPi / 180.0; }

struct Grasp {
    Contacts positions;
    Contacts normals;
};

WrenchFrame frame_of(const Grasp& grasp) {
    SurfacePoints points;
    for (int i = 0; i < 4; ++i) {
        points.positions.push_back(grasp.positions[i]);
        points.normals.push_back(grasp.normals[i]);
    }
    return WrenchFrame::of(points);
}

ForceClosureResult run(const Grasp& grasp, double half_angle_deg, int cone_edges = 16) {
    ForceClosureParams params;
    params.half_angle_deg = half_angle_deg;
    params.cone_edges = cone_edges;
    return test_force_closure(grasp.positions, grasp.normals, frame_of(grasp), params);
}

// Regular tetrahedron inscribed in a sphere of `radius` about the origin, inward normals.
Grasp tetrahedron(double radius) {
    Grasp g;
    g.positions = {Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1)};
    for (int i = 0; i < 4; ++i) {
        g.positions[i] = g.positions[i].normalized() * radius;
        g.normals[i] = -g.positions[i].normalized();
    }
    return g;
}

Vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<double> gauss;
    Vec3 v;
    do {
        v = Vec3(gauss(rng), gauss(rng), gauss(rng));
    } while (v.norm() < 1e-6);
    return v.normalized();
}

// Contacts on a random ellipsoid with inward normals, optionally crowded into one cap (mostly not
// force closure) and with normals tilted off the surface normal, so both outcomes are common.
Grasp random_grasp(std::mt19937& rng) {
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    const Vec3 axes(0.5 + uni(rng), 0.5 + uni(rng), 0.5 + uni(rng));
    const bool cap = uni(rng) < 0.2;
    const Vec3 cap_center = random_unit(rng);
    const double cap_spread = 0.3 + 0.9 * uni(rng);
    const double tilt = uni(rng) < 0.5 ? 0.0 : 0.35;
    Grasp g;
    for (int i = 0; i < 4; ++i) {
        Vec3 u = random_unit(rng);
        if (cap) u = (cap_center + cap_spread * u).normalized();
        const Vec3 x = axes.cwiseProduct(u);
        Vec3 n = -x.cwiseQuotient(axes.cwiseProduct(axes)).normalized();
        if (tilt > 0.0) n = (n + tilt * random_unit(rng)).normalized();
        g.positions[i] = x;
        g.normals[i] = n;
    }
    return g;
}

// Test-local copy of the library's linearization: edge k of contact i is
// cos θ n + sin θ (cos φ_k t1 + sin φ_k t2), φ_k = 2πk/E, with t1 the tangential part of the
// direction to the first other contact (i+1, i+2, i+3 mod 4) whose tangential part exceeds 0.2
// of its length.
std::vector<Wrench> wrenches_of(const Grasp& g, const WrenchFrame& frame, double theta_deg,
                                int edges) {
    std::vector<Wrench> out;
    const double th = rad(theta_deg);
    for (int i = 0; i < 4; ++i) {
        const Vec3 n = g.normals[i].normalized();
        Vec3 t1 = Vec3::Zero();
        bool found = false;
        for (int k = 1; k < 4 && !found; ++k) {
            const Vec3 d = g.positions[(i + k) % 4] - g.positions[i];
            const Vec3 t = d - d.dot(n) * n;
            if (t.norm() > 0.2 * d.norm() && t.norm() > 0.0) {
                t1 = t.normalized();
                found = true;
            }
        }
        if (!found) {
            int axis = 0;
            n.cwiseAbs().minCoeff(&axis);
            t1 = n.cross(Vec3::Unit(axis)).normalized();
        }
        const Vec3 t2 = n.cross(t1);
        const Vec3 r = (g.positions[i] - frame.center) / frame.length;
        for (int k = 0; k < edges; ++k) {
            const double phi = 2.0 * kPi * k / edges;
            const Vec3 f =
                std::cos(th) * n + std::sin(th) * (std::cos(phi) * t1 + std::sin(phi) * t2);
            Wrench w;
            w << f, r.cross(f);
            out.push_back(w);
        }
    }
    return out;
}

// Wolfe's minimum-norm-point algorithm: the point of conv(points) nearest the origin, with its
// convex weights (for certificates). Independent of the library's simplex.
struct NearestPoint {
    Wrench x;
    std::vector<double> weights;
};

NearestPoint min_norm_point(const std::vector<Wrench>& p) {
    const int n = static_cast<int>(p.size());
    std::vector<int> set;
    std::vector<double> lambda;
    int first = 0;
    for (int k = 1; k < n; ++k) {
        if (p[k].squaredNorm() < p[first].squaredNorm()) first = k;
    }
    set.push_back(first);
    lambda.push_back(1.0);
    Wrench x = p[first];
    double scale = 0.0;
    for (const Wrench& q : p) scale = std::max(scale, q.squaredNorm());
    for (int major = 0; major < 1000; ++major) {
        int j = 0;
        for (int k = 1; k < n; ++k) {
            if (p[k].dot(x) < p[j].dot(x)) j = k;
        }
        if (x.squaredNorm() - p[j].dot(x) <= 1e-15 * scale) break;
        if (std::find(set.begin(), set.end(), j) != set.end()) break;  // no progress possible
        set.push_back(j);
        lambda.push_back(0.0);
        for (int minor = 0; minor < 100; ++minor) {
            // Affine minimum-norm point of the current set: [PᵀP 1; 1ᵀ 0] [α; μ] = [0; 1].
            const int s = static_cast<int>(set.size());
            Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(s + 1, s + 1);
            for (int a = 0; a < s; ++a) {
                for (int b = 0; b < s; ++b) kkt(a, b) = p[set[a]].dot(p[set[b]]);
                kkt(a, s) = 1.0;
                kkt(s, a) = 1.0;
            }
            Eigen::VectorXd rhs = Eigen::VectorXd::Zero(s + 1);
            rhs(s) = 1.0;
            const Eigen::VectorXd alpha = kkt.completeOrthogonalDecomposition().solve(rhs);
            bool positive = true;
            for (int a = 0; a < s; ++a) positive = positive && alpha(a) > 1e-14;
            if (positive) {
                for (int a = 0; a < s; ++a) lambda[a] = alpha(a);
                break;
            }
            double step = 1.0;
            for (int a = 0; a < s; ++a) {
                if (alpha(a) <= 1e-14) step = std::min(step, lambda[a] / (lambda[a] - alpha(a)));
            }
            for (int a = 0; a < s; ++a) lambda[a] = (1.0 - step) * lambda[a] + step * alpha(a);
            for (int a = s - 1; a >= 0; --a) {
                if (lambda[a] <= 1e-14) {
                    set.erase(set.begin() + a);
                    lambda.erase(lambda.begin() + a);
                }
            }
        }
        double total = 0.0;
        for (double l : lambda) total += l;
        x.setZero();
        for (std::size_t a = 0; a < set.size(); ++a) {
            lambda[a] /= total;
            x += lambda[a] * p[set[a]];
        }
    }
    NearestPoint result{x, std::vector<double>(p.size(), 0.0)};
    for (std::size_t a = 0; a < set.size(); ++a) result.weights[set[a]] = lambda[a];
    return result;
}

enum class Oracle { kForceClosure, kNotForceClosure, kUndecided };

// Decides "origin strictly inside conv(w)" with checked certificates: if the nearest point x* is
// away from the origin, u = -x* has max_j u·w_j < 0; otherwise the 12 points ±δ e_i are shown to
// be convex combinations of the w_j (so the cross-polytope they span, and a ball, is inside).
Oracle hull_oracle(const std::vector<Wrench>& w, double delta) {
    const NearestPoint origin = min_norm_point(w);
    if (origin.x.norm() > 1e-9) {
        double support = -std::numeric_limits<double>::infinity();
        for (const Wrench& wj : w) support = std::max(support, -origin.x.dot(wj));
        return support < 0.0 ? Oracle::kNotForceClosure : Oracle::kUndecided;
    }
    for (int i = 0; i < 6; ++i) {
        for (const double sign : {1.0, -1.0}) {
            const Wrench q = sign * delta * Wrench::Unit(i);
            std::vector<Wrench> shifted;
            for (const Wrench& wj : w) shifted.push_back(wj - q);
            const NearestPoint near = min_norm_point(shifted);
            Wrench combination = Wrench::Zero();
            double total = 0.0;
            for (std::size_t j = 0; j < w.size(); ++j) {
                if (near.weights[j] < 0.0) return Oracle::kUndecided;
                combination += near.weights[j] * w[j];
                total += near.weights[j];
            }
            if (std::abs(total - 1.0) > 1e-12 || (combination - q).norm() > 1e-3 * delta) {
                return Oracle::kUndecided;
            }
        }
    }
    return Oracle::kForceClosure;
}

// ---------------------------------------------------------------------------------------------
// WrenchFrame

TEST(WrenchFrame, IsCentroidAndLargestDistance) {
    SurfacePoints points;
    points.positions = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, 2)};
    points.normals.assign(4, Vec3(0, 0, 1));
    const WrenchFrame frame = WrenchFrame::of(points);
    EXPECT_NEAR((frame.center - Vec3(0.5, 0.5, 0.5)).norm(), 0.0, 1e-15);
    // Farthest are the three axis points: |(1.5, -0.5, -0.5)| = sqrt(2.75).
    EXPECT_NEAR(frame.length, std::sqrt(2.75), 1e-15);
}

TEST(WrenchFrame, CoincidentPointsGiveUnitLength) {
    SurfacePoints points;
    points.positions.assign(5, Vec3(0.3, -0.2, 7.0));
    points.normals.assign(5, Vec3(0, 0, 1));
    const WrenchFrame frame = WrenchFrame::of(points);
    EXPECT_NEAR((frame.center - Vec3(0.3, -0.2, 7.0)).norm(), 0.0, 1e-14);
    EXPECT_EQ(frame.length, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Hand-derived cases

// By symmetry Σ_j w_j = 0 (the tangential edge parts cancel per cone, Σ n_i = 0, and n_i ∥ r_i
// gives no torque), so uniform λ = 1/m is feasible and attains the bound t <= 1/m of Σ λ = 1.
TEST(ForceClosure, TetrahedronOnUnitSphere) {
    const ForceClosureResult r = run(tetrahedron(1.0), 10.0);
    EXPECT_TRUE(r.force_closure);
    EXPECT_EQ(r.rank, 6);
    EXPECT_GT(r.margin, 0.0);
    EXPECT_NEAR(r.margin, 1.0 / 64.0, 1e-12);
}

TEST(ForceClosure, TetrahedronOnFiveCentimetreSphere) {
    const Grasp g = tetrahedron(0.05);
    EXPECT_NEAR(frame_of(g).length, 0.05, 1e-15);
    const ForceClosureResult r = run(g, 10.0);
    EXPECT_TRUE(r.force_closure);
    EXPECT_EQ(r.rank, 6);
    EXPECT_NEAR(r.margin, 1.0 / 64.0, 1e-12);
}

// Any friction makes the tetrahedron grasp force closure, and any valid edge count works.
TEST(ForceClosure, TetrahedronWithSmallAngleAndVariousEdgeCounts) {
    for (const int edges : {3, 4, 7, 16, 40, 100}) {
        const ForceClosureResult r = run(tetrahedron(1.0), 1.0, edges);
        EXPECT_TRUE(r.force_closure) << edges;
        EXPECT_EQ(r.rank, 6) << edges;
        EXPECT_NEAR(r.margin, 1.0 / (4.0 * edges), 1e-12) << edges;
    }
}

// Inward normals within 30° of +z and θ = 10°: every cone edge has f_z >= cos 40° > 0, so
// u = -e_z separates every wrench strictly from the origin.
TEST(ForceClosure, ConesInOpenHalfSpaceAreNotForceClosure) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int trial = 0; trial < 20; ++trial) {
        Grasp g;
        for (int i = 0; i < 4; ++i) {
            const double polar = rad(30.0) * uni(rng);
            const double azimuth = 2.0 * kPi * uni(rng);
            // Bottom cap of the unit sphere: the inward normal -x is within `polar` of +z.
            g.positions[i] = Vec3(std::sin(polar) * std::cos(azimuth),
                                  std::sin(polar) * std::sin(azimuth), -std::cos(polar));
            g.normals[i] = -g.positions[i];
            ASSERT_GT(g.normals[i].z(), std::cos(rad(30.0)) - 1e-12);
        }
        for (const Wrench& w : wrenches_of(g, frame_of(g), 10.0, 16)) {
            ASSERT_GT(w(2), std::cos(rad(40.0)) - 1e-12);
        }
        const ForceClosureResult r = run(g, 10.0);
        EXPECT_FALSE(r.force_closure);
        // Strict separation forces some λ_j < 0 in every solution of W λ = 0, Σ λ = 1.
        EXPECT_LT(r.margin, 0.0);
    }
}

// "Fig. 2": the normals lie in the open half-space z > 0, yet the grasp is force closure. Forces
// through a common point p that positively span R^3 and lie strictly inside the (linearized)
// cones prove force closure (they balance with positive weights, and the cones' wrench spaces
// together span R^6).
class FigureTwo : public ::testing::Test {
  protected:
    void SetUp() override {
        const std::array<double, 4> distance = {1.0, 1.2, 0.9, 1.1};
        for (int i = 0; i < 3; ++i) {
            const double psi = 2.0 * kPi * i / 3.0;
            // v_i: horizontal at 120° spacing, tilted 5° down; n_i: v_i rotated 9° toward +z.
            v_[i] = Vec3(std::cos(rad(5)) * std::cos(psi), std::cos(rad(5)) * std::sin(psi),
                         -std::sin(rad(5)));
            grasp_.normals[i] = Vec3(std::cos(rad(4)) * std::cos(psi),
                                     std::cos(rad(4)) * std::sin(psi), std::sin(rad(4)));
        }
        v_[3] = Vec3(0, 0, 1);
        grasp_.normals[3] = v_[3];
        for (int i = 0; i < 4; ++i) grasp_.positions[i] = -distance[i] * v_[i];
    }

    double angle_to_normal(int i, const Vec3& f) const {
        return std::acos(std::clamp(f.normalized().dot(grasp_.normals[i]), -1.0, 1.0));
    }

    // Asserts that the forces from the contacts toward p are strictly inside a 16-edge inscribed
    // cone of half angle θ (whose inscribed circular cone has tan θ_in = tan θ cos(π/16)) and
    // balance with strictly positive weights while spanning R^3.
    void expect_concurrent_certificate(const Vec3& p, double theta_deg) const {
        const double theta_in = std::atan(std::tan(rad(theta_deg)) * std::cos(kPi / 16.0));
        Eigen::Matrix<double, 3, 4> forces;
        for (int i = 0; i < 4; ++i) {
            forces.col(i) = (p - grasp_.positions[i]).normalized();
            EXPECT_LT(angle_to_normal(i, forces.col(i)), theta_in - 1e-3) << i;
        }
        Eigen::FullPivLU<Eigen::Matrix<double, 3, 4>> lu(forces);
        ASSERT_EQ(lu.rank(), 3);
        Eigen::Vector4d weights = lu.kernel().col(0);
        if (weights(0) < 0) weights = -weights;
        for (int i = 0; i < 4; ++i) EXPECT_GT(weights(i), 1e-6 * weights.norm()) << i;
    }

    Grasp grasp_;
    std::array<Vec3, 4> v_;
};

TEST_F(FigureTwo, GeometryIsAsClaimed) {
    for (int i = 0; i < 4; ++i) EXPECT_GT(grasp_.normals[i].z(), 0.0) << "open half-space z > 0";
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(angle_to_normal(i, v_[i]), rad(9.0), 1e-12);
        EXPECT_LT(v_[i].z(), 0.0);
    }
    const Contacts& s = grasp_.positions;
    Eigen::Matrix3d spread;
    spread << s[1] - s[0], s[2] - s[0], s[3] - s[0];
    EXPECT_GT(std::abs(spread.determinant()), 1e-3) << "contacts are not coplanar";
}

TEST_F(FigureTwo, ForceClosureAtTenDegrees) {
    expect_concurrent_certificate(Vec3::Zero(), 10.0);
    const ForceClosureResult r = run(grasp_, 10.0);
    EXPECT_TRUE(r.force_closure);
    EXPECT_EQ(r.rank, 6);
    EXPECT_GT(r.margin, 1e-6);
}

// At θ = 8° the forces v_i (9° off the normals) are outside the cones, but that does not break
// force closure: concurrency at p = (0, 0, h) works for h in about (0.021, 0.089). Side force i
// then has elevation atan(h / (d_i cos 5°) - tan 5°) in (-4°, 0°), i.e. within 8° of n_i, and
// the three side forces point downward on balance (Σ tan elevation < 0), so +z balances them.
TEST_F(FigureTwo, StillForceClosureAtEightDegreesViaAnotherConcurrencyPoint) {
    const double theta_in = std::atan(std::tan(rad(8.0)) * std::cos(kPi / 16.0));
    for (int i = 0; i < 3; ++i) EXPECT_GT(angle_to_normal(i, v_[i]), theta_in);
    expect_concurrent_certificate(Vec3(0, 0, 0.05), 8.0);
    const ForceClosureResult r = run(grasp_, 8.0);
    EXPECT_TRUE(r.force_closure);
    EXPECT_GT(r.margin, 1e-6);
}

// Below 4° every cone edge has elevation > 4° - θ > 0, so u = -e_z separates: not force closure.
TEST_F(FigureTwo, NotForceClosureBelowFourDegrees) {
    for (const double theta : {1.0, 3.0, 3.9}) {
        for (const Wrench& w : wrenches_of(grasp_, frame_of(grasp_), theta, 16)) {
            ASSERT_GT(w(2), 0.0);
        }
        const ForceClosureResult r = run(grasp_, theta);
        EXPECT_FALSE(r.force_closure) << theta;
        EXPECT_LT(r.margin, 0.0) << theta;
    }
}

// Four contacts at one point: every torque is r × f for the same r, so rank = 3.
TEST(ForceClosure, CoincidentContactsHaveRankThree) {
    Grasp g;
    for (int i = 0; i < 4; ++i) g.positions[i] = Vec3(0.1, 0.2, 0.3);
    g.normals = {Vec3(1, 1, 1).normalized(), Vec3(1, -1, -1).normalized(),
                 Vec3(-1, 1, -1).normalized(), Vec3(-1, -1, 1).normalized()};
    const ForceClosureResult r = run(g, 20.0);
    EXPECT_EQ(r.rank, 3);
    EXPECT_FALSE(r.force_closure);
}

// Collinear contacts: no force applied on the line has a moment about it, so rank = 5.
TEST(ForceClosure, CollinearContactsHaveRankFive) {
    Grasp g;
    g.positions = {Vec3(0, 0, -1), Vec3(0, 0, -0.3), Vec3(0, 0, 0.4), Vec3(0, 0, 1)};
    g.normals = {Vec3(1, 0, 0), Vec3(-1, 0.2, 0).normalized(), Vec3(0, 1, 0.1).normalized(),
                 Vec3(0, -1, -0.3).normalized()};
    const ForceClosureResult r = run(g, 30.0);
    EXPECT_EQ(r.rank, 5);
    EXPECT_FALSE(r.force_closure);
}

// Equal normals: the translation n / cos θ has velocity·f = 1 for every edge f, so no λ has
// W λ = 0 and Σ λ = 1 (the LP is infeasible) and the margin is not positive.
TEST(ForceClosure, ParallelNormalsAreNotForceClosure) {
    Grasp g;
    g.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0.1), Vec3(0, 1, -0.2), Vec3(0.3, 0.4, 0.5)};
    for (int i = 0; i < 4; ++i) g.normals[i] = Vec3(0, 0, 1);
    const ForceClosureResult r = run(g, 45.0);
    EXPECT_FALSE(r.force_closure);
    EXPECT_LE(r.margin, 0.0);
    // max over an empty feasible set
    EXPECT_EQ(r.margin, -std::numeric_limits<double>::infinity());
}

// ---------------------------------------------------------------------------------------------
// Properties

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
    std::normal_distribution<double> gauss;
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    return q.normalized().toRotationMatrix();
}

void expect_same(const ForceClosureResult& a, const ForceClosureResult& b) {
    EXPECT_EQ(a.force_closure, b.force_closure);
    EXPECT_EQ(a.rank, b.rank);
    EXPECT_NEAR(a.margin, b.margin, 1e-12 + 1e-9 * std::abs(a.margin));
}

TEST(ForceClosure, InvariantUnderRigidMotionAndScaling) {
    std::mt19937 rng(11);
    std::vector<Grasp> grasps = {tetrahedron(1.0)};
    for (int k = 0; k < 40; ++k) grasps.push_back(random_grasp(rng));
    int closures = 0;
    for (const Grasp& g : grasps) {
        const WrenchFrame frame = frame_of(g);
        ForceClosureParams params;
        params.half_angle_deg = 30.0;
        const ForceClosureResult base = test_force_closure(g.positions, g.normals, frame, params);
        closures += base.force_closure;

        const Eigen::Matrix3d rot = random_rotation(rng);
        const Vec3 shift = 3.0 * random_unit(rng);
        Grasp moved;
        for (int i = 0; i < 4; ++i) {
            moved.positions[i] = rot * g.positions[i] + shift;
            moved.normals[i] = rot * g.normals[i];
        }
        WrenchFrame moved_frame;
        moved_frame.center = rot * frame.center + shift;
        moved_frame.length = frame.length;
        expect_same(base, test_force_closure(moved.positions, moved.normals, moved_frame, params));

        const double scale = 0.013;
        Grasp scaled = g;
        for (Vec3& p : scaled.positions) p *= scale;
        WrenchFrame scaled_frame;
        scaled_frame.center = frame.center * scale;
        scaled_frame.length = frame.length * scale;
        expect_same(base,
                    test_force_closure(scaled.positions, scaled.normals, scaled_frame, params));
    }
    EXPECT_GE(closures, 5);
    EXPECT_LE(closures, 36);
}

// The 16-gon of half angle θ2 > θ1 contains that of θ1 (same phases, larger radius).
TEST(ForceClosure, StaysForceClosureForLargerAngles) {
    std::mt19937 rng(13);
    int became_closure = 0;
    for (int k = 0; k < 60; ++k) {
        const Grasp g = random_grasp(rng);
        bool closed = false;
        for (double theta = 2.0; theta < 60.0; theta += 4.0) {
            const ForceClosureResult r = run(g, theta);
            if (closed) {
                EXPECT_TRUE(r.force_closure) << "grasp " << k << " θ " << theta;
            }
            if (r.force_closure && !closed && theta > 2.0) ++became_closure;
            closed = closed || r.force_closure;
        }
    }
    EXPECT_GE(became_closure, 5);
}

TEST(ForceClosure, AgreesWithMinimumNormPointOracleOnRandomGrasps) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> angle(10.0, 40.0);
    int compared = 0;
    int closures = 0;
    for (int k = 0; k < 300; ++k) {
        const Grasp g = random_grasp(rng);
        const double theta = angle(rng);
        const WrenchFrame frame = frame_of(g);
        ForceClosureParams params;
        params.half_angle_deg = theta;
        const ForceClosureResult r = test_force_closure(g.positions, g.normals, frame, params);
        if (std::abs(r.margin) < 1e-7) continue;
        const Oracle oracle = hull_oracle(wrenches_of(g, frame, theta, 16), 1e-7);
        ASSERT_NE(oracle, Oracle::kUndecided) << "grasp " << k << " margin " << r.margin;
        EXPECT_EQ(r.force_closure, oracle == Oracle::kForceClosure)
            << "grasp " << k << " margin " << r.margin;
        EXPECT_EQ(r.rank, 6);
        ++compared;
        closures += r.force_closure;
    }
    EXPECT_GE(compared, 290);
    EXPECT_GE(closures, 60);
    EXPECT_LE(closures, compared - 60);
}

// The oracle itself must be able to say both things.
TEST(ForceClosure, OracleDecidesHandDerivedCases) {
    const Grasp tet = tetrahedron(1.0);
    EXPECT_EQ(hull_oracle(wrenches_of(tet, frame_of(tet), 10.0, 16), 1e-7), Oracle::kForceClosure);
    Grasp flat;
    flat.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0.1), Vec3(0, 1, -0.2), Vec3(0.3, 0.4, 0.5)};
    for (int i = 0; i < 4; ++i) flat.normals[i] = Vec3(0, 0.2, 1).normalized();
    EXPECT_EQ(hull_oracle(wrenches_of(flat, frame_of(flat), 30.0, 16), 1e-7),
              Oracle::kNotForceClosure);
}

// The LP optimum by brute force for 3-edge cones (m = 12): with λ = μ + t·1, the LP is
// max τ s.t. W μ + τ W 1 / m = 0, Σ μ + τ = 1, μ >= 0, τ free (t = τ / m); its optimum is attained
// at a basic solution, i.e. on 7 of the 13 columns, so trying all C(13, 7) bases finds it.
double brute_force_margin(const std::vector<Wrench>& w) {
    const int m = static_cast<int>(w.size());
    Eigen::MatrixXd a(7, m + 1);
    Wrench mean = Wrench::Zero();
    for (int j = 0; j < m; ++j) {
        a.block<6, 1>(0, j) = w[j];
        a(6, j) = 1.0;
        mean += w[j] / m;
    }
    a.block<6, 1>(0, m) = mean;
    a(6, m) = 1.0;
    Eigen::VectorXd b = Eigen::VectorXd::Zero(7);
    b(6) = 1.0;
    double best = -std::numeric_limits<double>::infinity();
    std::vector<int> idx = {0, 1, 2, 3, 4, 5, 6};
    const int n = m + 1;
    while (true) {
        Eigen::Matrix<double, 7, 7> basis;
        for (int k = 0; k < 7; ++k) basis.col(k) = a.col(idx[k]);
        const Eigen::FullPivLU<Eigen::Matrix<double, 7, 7>> lu(basis);
        if (lu.rank() == 7) {
            const Eigen::Matrix<double, 7, 1> x = lu.solve(b);
            bool feasible = true;
            double tau = 0.0;
            for (int k = 0; k < 7; ++k) {
                if (idx[k] == m) {
                    tau = x(k);
                } else if (x(k) < -1e-12) {
                    feasible = false;
                }
            }
            if (feasible) best = std::max(best, tau / m);
        }
        int k = 6;
        while (k >= 0 && idx[k] == n - 7 + k) --k;
        if (k < 0) break;
        ++idx[k];
        for (int j = k + 1; j < 7; ++j) idx[j] = idx[j - 1] + 1;
    }
    return best;
}

TEST(ForceClosure, MarginMatchesVertexEnumerationOnThreeEdgeCones) {
    std::mt19937 rng(19);
    std::uniform_real_distribution<double> angle(10.0, 40.0);
    std::vector<Grasp> grasps = {tetrahedron(1.0)};
    for (int k = 0; k < 40; ++k) grasps.push_back(random_grasp(rng));
    int positive = 0;
    for (std::size_t k = 0; k < grasps.size(); ++k) {
        const double theta = angle(rng);
        const ForceClosureResult r = run(grasps[k], theta, 3);
        const double exact =
            brute_force_margin(wrenches_of(grasps[k], frame_of(grasps[k]), theta, 3));
        EXPECT_NEAR(r.margin, exact, 1e-10) << "grasp " << k;
        positive += exact > 0.0;
    }
    EXPECT_GE(positive, 5);
    EXPECT_LE(positive, 36);
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(ForceClosure, RejectsBadHalfAngle) {
    const Grasp g = tetrahedron(1.0);
    for (const double bad : {0.0, 90.0, -5.0, 120.0, std::numeric_limits<double>::quiet_NaN()}) {
        ForceClosureParams params;
        params.half_angle_deg = bad;
        try {
            test_force_closure(g.positions, g.normals, frame_of(g), params);
            ADD_FAILURE() << "no error for half_angle_deg " << bad;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), "half_angle_deg");
            EXPECT_NE(e.message().find("must be in (0, 90)"), std::string::npos) << e.message();
        }
    }
}

TEST(ForceClosure, RejectsTooFewConeEdges) {
    const Grasp g = tetrahedron(1.0);
    for (const int bad : {2, 0, -3}) {
        ForceClosureParams params;
        params.cone_edges = bad;
        try {
            test_force_closure(g.positions, g.normals, frame_of(g), params);
            ADD_FAILURE() << "no error for cone_edges " << bad;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), "cone_edges");
            EXPECT_NE(e.message().find(std::to_string(bad)), std::string::npos) << e.message();
        }
    }
}

TEST(ForceClosure, RejectsBadFrameAndNormals) {
    Grasp g = tetrahedron(1.0);
    WrenchFrame frame = frame_of(g);
    frame.length = 0.0;
    try {
        test_force_closure(g.positions, g.normals, frame, ForceClosureParams{});
        ADD_FAILURE() << "no error for a zero frame length";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "frame");
    }
    g.normals[2] = Vec3::Zero();
    try {
        test_force_closure(g.positions, g.normals, frame_of(g), ForceClosureParams{});
        ADD_FAILURE() << "no error for a zero normal";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "normals");
    }
}

}  // namespace
}  // namespace fcgrasp
