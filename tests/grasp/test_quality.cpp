#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/quality.hpp"
#include "grasp/search.hpp"
#include "tests/common/shapes.hpp"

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

QualityParams quality(double half_angle_deg, int cone_edges = 8) {
    QualityParams params;
    params.half_angle_deg = half_angle_deg;
    params.cone_edges = cone_edges;
    return params;
}

double epsilon(const Grasp& g, const QualityParams& params) {
    return ferrari_canny_epsilon(g.positions, g.normals, frame_of(g), params);
}

double bound(const Grasp& g, const QualityParams& params) {
    return epsilon_upper_bound(g.positions, g.normals, frame_of(g), params);
}

bool closure(const Grasp& g, double half_angle_deg, int cone_edges) {
    ForceClosureParams params;
    params.half_angle_deg = half_angle_deg;
    params.cone_edges = cone_edges;
    return test_force_closure(g.positions, g.normals, frame_of(g), params).force_closure;
}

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

// Test-local copy of the library's linearization (see test_force_closure.cpp).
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

double support(const std::vector<Wrench>& wrenches, const Wrench& u) {
    double best = -std::numeric_limits<double>::infinity();
    for (const Wrench& w : wrenches) best = std::max(best, u.dot(w));
    return best;
}

Wrench random_direction(std::mt19937& rng) {
    std::normal_distribution<double> gauss;
    Wrench u;
    for (int d = 0; d < 6; ++d) u(d) = gauss(rng);
    return u.normalized();
}

// Exact ε by brute force over all 6-point subsets: a subset spanning a hyperplane with every
// point on one side is a facet, and ε is the least distance from the origin to a facet, or 0 if
// the origin is not strictly on the inner side of all of them.
double brute_force_epsilon(const std::vector<Wrench>& pts) {
    const int n = static_cast<int>(pts.size());
    double eps = std::numeric_limits<double>::infinity();
    std::array<int, 6> idx = {0, 1, 2, 3, 4, 5};
    while (true) {
        Eigen::Matrix<double, 5, 6> diffs;
        for (int k = 1; k < 6; ++k) diffs.row(k - 1) = (pts[idx[k]] - pts[idx[0]]).transpose();
        Eigen::FullPivLU<Eigen::Matrix<double, 5, 6>> lu(diffs);
        lu.setThreshold(1e-9);
        if (lu.rank() == 5) {
            const Wrench a = lu.kernel().col(0).normalized();
            const double b = a.dot(pts[idx[0]]);
            double lo = 0.0;
            double hi = 0.0;
            for (const Wrench& p : pts) {
                lo = std::min(lo, a.dot(p) - b);
                hi = std::max(hi, a.dot(p) - b);
            }
            if (hi <= 1e-12) eps = std::min(eps, b);    // outward normal a: origin side is b > 0
            if (lo >= -1e-12) eps = std::min(eps, -b);  // outward normal -a
        }
        int k = 5;
        while (k >= 0 && idx[k] == n - 6 + k) --k;
        if (k < 0) break;
        ++idx[k];
        for (int j = k + 1; j < 6; ++j) idx[j] = idx[j - 1] + 1;
    }
    return std::max(eps, 0.0);
}

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
    std::normal_distribution<double> gauss;
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    return q.normalized().toRotationMatrix();
}

// ---------------------------------------------------------------------------------------------

TEST(Quality, TetrahedronHasPositiveEpsilonIndependentOfSize) {
    const double unit = epsilon(tetrahedron(1.0), quality(10.0));
    const double small = epsilon(tetrahedron(0.05), quality(10.0));
    EXPECT_GT(unit, 0.0);
    // Both grasps are the same after dividing positions by the frame length.
    EXPECT_NEAR(small, unit, 1e-9 * unit);
    EXPECT_GE(bound(tetrahedron(1.0), quality(10.0)), unit);
}

TEST(Quality, ConesInOpenHalfSpaceHaveZeroEpsilon) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int trial = 0; trial < 20; ++trial) {
        Grasp g;
        for (int i = 0; i < 4; ++i) {
            const double polar = rad(30.0) * uni(rng);
            const double azimuth = 2.0 * kPi * uni(rng);
            g.positions[i] = Vec3(std::sin(polar) * std::cos(azimuth),
                                  std::sin(polar) * std::sin(azimuth), -std::cos(polar));
            g.normals[i] = -g.positions[i];
        }
        EXPECT_EQ(epsilon(g, quality(10.0)), 0.0);
        EXPECT_GE(bound(g, quality(10.0)), 0.0);
    }
}

TEST(Quality, FigureTwoGraspHasPositiveEpsilon) {
    const std::array<double, 4> distance = {1.0, 1.2, 0.9, 1.1};
    Grasp g;
    for (int i = 0; i < 3; ++i) {
        const double psi = 2.0 * kPi * i / 3.0;
        const Vec3 v(std::cos(rad(5)) * std::cos(psi), std::cos(rad(5)) * std::sin(psi),
                     -std::sin(rad(5)));
        g.positions[i] = -distance[i] * v;
        g.normals[i] = Vec3(std::cos(rad(4)) * std::cos(psi), std::cos(rad(4)) * std::sin(psi),
                            std::sin(rad(4)));
    }
    g.positions[3] = Vec3(0, 0, -distance[3]);
    g.normals[3] = Vec3(0, 0, 1);
    EXPECT_GT(epsilon(g, quality(10.0)), 0.0);
    // Below 4° all forces point up (see test_force_closure.cpp), so ε = 0.
    EXPECT_EQ(epsilon(g, quality(3.0)), 0.0);
}

// Rank 3 input would make qhull fail; ε must be 0 quietly.
TEST(Quality, DegenerateGraspsHaveZeroEpsilonAndStaySilent) {
    Grasp coincident;
    for (int i = 0; i < 4; ++i) coincident.positions[i] = Vec3(0.1, 0.2, 0.3);
    coincident.normals = {Vec3(1, 1, 1).normalized(), Vec3(1, -1, -1).normalized(),
                          Vec3(-1, 1, -1).normalized(), Vec3(-1, -1, 1).normalized()};
    Grasp collinear;
    collinear.positions = {Vec3(0, 0, -1), Vec3(0, 0, -0.3), Vec3(0, 0, 0.4), Vec3(0, 0, 1)};
    collinear.normals = {Vec3(1, 0, 0), Vec3(-1, 0.2, 0).normalized(), Vec3(0, 1, 0.1).normalized(),
                         Vec3(0, -1, -0.3).normalized()};
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    const double e_coincident = epsilon(coincident, quality(20.0));
    const double e_collinear = epsilon(collinear, quality(30.0));
    std::mt19937 rng(3);
    for (int k = 0; k < 30; ++k) epsilon(random_grasp(rng), quality(15.0));
    const std::string out = testing::internal::GetCapturedStdout();
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(e_coincident, 0.0);
    EXPECT_EQ(e_collinear, 0.0);
    EXPECT_EQ(out, "");
    EXPECT_EQ(err, "");
}

TEST(Quality, InvariantUnderRigidMotionAndScaling) {
    std::mt19937 rng(23);
    std::vector<Grasp> grasps = {tetrahedron(1.0)};
    for (int k = 0; k < 30; ++k) grasps.push_back(random_grasp(rng));
    int positive = 0;
    for (const Grasp& g : grasps) {
        const WrenchFrame frame = frame_of(g);
        const QualityParams params = quality(15.0);
        const double base = ferrari_canny_epsilon(g.positions, g.normals, frame, params);
        positive += base > 0.0;

        const Eigen::Matrix3d rot = random_rotation(rng);
        const Vec3 shift = 2.0 * random_unit(rng);
        Grasp moved;
        for (int i = 0; i < 4; ++i) {
            moved.positions[i] = rot * g.positions[i] + shift;
            moved.normals[i] = rot * g.normals[i];
        }
        WrenchFrame moved_frame;
        moved_frame.center = rot * frame.center + shift;
        moved_frame.length = frame.length;
        EXPECT_NEAR(ferrari_canny_epsilon(moved.positions, moved.normals, moved_frame, params),
                    base, 1e-9 * base + 1e-15);

        const double scale = 40.0;
        Grasp scaled = g;
        for (Vec3& p : scaled.positions) p *= scale;
        WrenchFrame scaled_frame;
        scaled_frame.center = frame.center * scale;
        scaled_frame.length = frame.length * scale;
        EXPECT_NEAR(ferrari_canny_epsilon(scaled.positions, scaled.normals, scaled_frame, params),
                    base, 1e-9 * base + 1e-15);
    }
    EXPECT_GE(positive, 5);
}

TEST(Quality, TetrahedronEpsilonIncreasesWithAngle) {
    double previous = 0.0;
    for (double theta = 2.0; theta <= 40.0; theta += 2.0) {
        const double e = epsilon(tetrahedron(1.0), quality(theta));
        EXPECT_GT(e, previous) << "θ = " << theta;
        previous = e;
    }
}

TEST(Quality, UpperBoundDominatesEpsilon) {
    std::mt19937 rng(29);
    std::uniform_real_distribution<double> angle(10.0, 40.0);
    int positive = 0;
    for (int k = 0; k < 200; ++k) {
        const Grasp g = random_grasp(rng);
        const QualityParams params = quality(angle(rng));
        const double e = epsilon(g, params);
        const double ub = bound(g, params);
        EXPECT_GE(ub, e) << "grasp " << k;
        EXPECT_GE(e, 0.0);
        positive += e > 0.0;
    }
    EXPECT_GE(positive, 30);
    EXPECT_LE(positive, 170);
}

// No direction u can have support below ε, the radius of the ball inside the hull.
TEST(Quality, EpsilonIsBelowSupportInRandomDirections) {
    std::mt19937 rng(31);
    int checked = 0;
    for (int k = 0; k < 100 && checked < 20; ++k) {
        const Grasp g = random_grasp(rng);
        const double e = epsilon(g, quality(30.0));
        if (e <= 0.0) continue;
        ++checked;
        const std::vector<Wrench> w = wrenches_of(g, frame_of(g), 30.0, 8);
        double least = std::numeric_limits<double>::infinity();
        for (int s = 0; s < 3000; ++s) least = std::min(least, support(w, random_direction(rng)));
        EXPECT_GE(least, e - 1e-12) << "grasp " << k;
    }
    EXPECT_EQ(checked, 20);
}

// Exact check on small cones (3 and 4 edges) against facet enumeration, which also guards
// against ε being too small (the sampling test above only bounds it from above).
TEST(Quality, MatchesBruteForceFacetEnumeration) {
    std::mt19937 rng(37);
    std::vector<Grasp> grasps = {tetrahedron(1.0)};
    for (int k = 0; k < 8; ++k) grasps.push_back(random_grasp(rng));
    int positive = 0;
    for (std::size_t k = 0; k < grasps.size(); ++k) {
        const Grasp& g = grasps[k];
        for (const int edges : {3, 4}) {
            const double theta = 25.0;
            const double e = epsilon(g, quality(theta, edges));
            const double exact = brute_force_epsilon(wrenches_of(g, frame_of(g), theta, edges));
            EXPECT_NEAR(e, exact, 1e-9 * std::max(exact, 1.0)) << "grasp " << k << " E " << edges;
            positive += exact > 0.0;
        }
    }
    EXPECT_GE(positive, 4);
}

TEST(Quality, ThreadsGiveTheSameResults) {
    std::mt19937 rng(41);
    std::vector<Grasp> grasps;
    for (int k = 0; k < 48; ++k) grasps.push_back(random_grasp(rng));
    std::vector<double> serial(grasps.size());
    for (std::size_t k = 0; k < grasps.size(); ++k) serial[k] = epsilon(grasps[k], quality(20.0));
    std::vector<double> parallel(grasps.size(), -1.0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([&, t] {
            for (std::size_t k = t; k < grasps.size(); k += 4) {
                parallel[k] = epsilon(grasps[k], quality(20.0));
            }
        });
    }
    for (std::thread& th : threads) th.join();
    for (std::size_t k = 0; k < grasps.size(); ++k) EXPECT_EQ(parallel[k], serial[k]) << k;
}

// ε and the exact test use the same cones: with equal edge counts, ε > 0 iff force closure
// (apart from grasps within round-off of the boundary, which random sampling does not hit). In
// particular the hull must confirm every grasp the LP calls force closure.
TEST(Quality, PositiveExactlyWhenForceClosure) {
    std::mt19937 rng(43);
    int positive = 0;
    for (int k = 0; k < 100; ++k) {
        const Grasp g = random_grasp(rng);
        const bool fc = closure(g, 25.0, 8);
        EXPECT_EQ(epsilon(g, quality(25.0, 8)) > 0.0, fc) << "grasp " << k;
        positive += fc;
    }
    EXPECT_GE(positive, 20);
    EXPECT_LE(positive, 80);
}

TEST(Quality, RejectsBadParameters) {
    const Grasp g = tetrahedron(1.0);
    const WrenchFrame frame = frame_of(g);
    for (const double bad : {0.0, 90.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
        for (const bool use_bound : {false, true}) {
            try {
                if (use_bound) {
                    epsilon_upper_bound(g.positions, g.normals, frame, quality(bad));
                } else {
                    ferrari_canny_epsilon(g.positions, g.normals, frame, quality(bad));
                }
                ADD_FAILURE() << "no error for half_angle_deg " << bad;
            } catch (const InputError& e) {
                EXPECT_EQ(e.subject(), "half_angle_deg");
            }
        }
    }
    for (const int bad : {2, 0}) {
        for (const bool use_bound : {false, true}) {
            try {
                if (use_bound) {
                    epsilon_upper_bound(g.positions, g.normals, frame, quality(10.0, bad));
                } else {
                    ferrari_canny_epsilon(g.positions, g.normals, frame, quality(10.0, bad));
                }
                ADD_FAILURE() << "no error for cone_edges " << bad;
            } catch (const InputError& e) {
                EXPECT_EQ(e.subject(), "cone_edges");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The nearest-facet expansion against qhull's complete hull (the oracle), on force-closure 4-sets
// of several kinds: grasps a real search returns (torus, ellipsoid), random grasps on ellipsoids,
// nearly coplanar contacts, and contacts whose cone barely holds the equilibrium (the half angle
// a hair above the smallest that gives force closure).

using test::torus_points;

SurfacePoints ellipsoid_points(int n, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const Vec3 axes(0.08, 0.05, 0.03);
    SurfacePoints pts;
    for (int k = 0; k < n; ++k) {
        const Vec3 u = random_unit(rng);
        const Vec3 x = axes.cwiseProduct(u);
        pts.positions.push_back(x);
        pts.normals.push_back(-x.cwiseQuotient(axes.cwiseProduct(axes)).normalized());
    }
    return pts;
}

struct Case {
    Grasp grasp;
    double half_angle_deg;
    WrenchFrame frame;
};

void add_search_cases(const SurfacePoints& pts, int every, std::vector<Case>* cases) {
    SearchParams sp;
    sp.depth = 3;
    sp.threads = 1;
    const SearchResult found = fc_grasp_search(pts, sp);
    const WrenchFrame frame = WrenchFrame::of(pts);
    for (std::size_t k = 0; k < found.grasps.size(); k += every) {
        Case c;
        for (int f = 0; f < 4; ++f) {
            c.grasp.positions[f] = pts.positions[found.grasps[k].indices[f]];
            c.grasp.normals[f] = pts.normals[found.grasps[k].indices[f]];
        }
        c.half_angle_deg = sp.half_angle_deg;
        c.frame = frame;
        cases->push_back(c);
    }
}

std::vector<Case> agreement_cases(std::size_t wanted) {
    std::vector<Case> cases;
    add_search_cases(torus_points(60, 3), 7, &cases);
    add_search_cases(ellipsoid_points(60, 5), 5, &cases);
    std::mt19937 rng(47);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    while (cases.size() < wanted) {
        Case c;
        const double kind = uni(rng);
        if (kind < 0.5) {
            c.grasp = random_grasp(rng);
        } else {
            // Nearly coplanar: contacts on an ellipse in z = 0, lifted by at most 1% of its size,
            // normals inward in the plane and tilted a little out of it.
            for (int i = 0; i < 4; ++i) {
                const double a = 2.0 * kPi * (i + 0.3 * uni(rng)) / 4.0;
                const Vec3 x(std::cos(a), 0.6 * std::sin(a), 0.01 * (uni(rng) - 0.5));
                c.grasp.positions[i] = x;
                c.grasp.normals[i] =
                    (-Vec3(x.x(), x.y() / 0.36, 0.0).normalized() + 0.2 * random_unit(rng))
                        .normalized();
            }
        }
        c.frame = frame_of(c.grasp);
        double theta = 5.0 + 30.0 * uni(rng);
        if (!closure(c.grasp, theta, 16)) continue;
        if (uni(rng) < 0.25) {
            // Near a cone's boundary: bisect the smallest half angle giving force closure.
            double lo = 0.5, hi = theta;
            if (closure(c.grasp, lo, 16)) continue;
            for (int it = 0; it < 30; ++it) {
                const double mid = 0.5 * (lo + hi);
                (closure(c.grasp, mid, 16) ? hi : lo) = mid;
            }
            theta = hi * (1.0 + 1e-4);
            if (!closure(c.grasp, theta, 16)) continue;
        }
        c.half_angle_deg = theta;
        cases.push_back(c);
    }
    return cases;
}

TEST(Quality, ExpandingHullMatchesQhull) {
    const std::vector<Case> cases = agreement_cases(2000);
    ASSERT_GE(cases.size(), 2000u);
    int compared = 0, joggled = 0, fell_back = 0, positive = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < cases.size(); ++k) {
        const Case& c = cases[k];
        const QualityParams params = quality(c.half_angle_deg, 16);
        bool jog = false;
        const double oracle =
            ferrari_canny_epsilon_qhull(c.grasp.positions, c.grasp.normals, c.frame, params, &jog);
        const EpsilonDetails fast =
            epsilon_details(c.grasp.positions, c.grasp.normals, c.frame, params);
        fell_back += fast.used_qhull;
        if (jog) {
            ++joggled;
            continue;
        }
        ++compared;
        positive += oracle > 0.0;
        const double error = std::abs(fast.epsilon - oracle) / std::max(oracle, 1e-300);
        if (oracle > 0.0) worst = std::max(worst, error);
        EXPECT_LE(std::abs(fast.epsilon - oracle), 1e-9 * oracle)
            << "case " << k << ": expansion " << fast.epsilon << ", qhull " << oracle;
        // Each bound is >= ε, the tighter one below the cheap one.
        const double cheap =
            epsilon_upper_bound(c.grasp.positions, c.grasp.normals, c.frame, params, 0);
        const double tight =
            epsilon_upper_bound(c.grasp.positions, c.grasp.normals, c.frame, params, 20);
        EXPECT_GE(tight, oracle * (1 - 1e-12)) << "case " << k;
        EXPECT_LE(tight, cheap) << "case " << k;
    }
    EXPECT_GE(compared, 1950);
    EXPECT_GE(positive, compared - 5);
    EXPECT_LE(fell_back, compared / 100) << "the expansion should rarely need qhull";
    RecordProperty("compared", compared);
    RecordProperty("joggled", joggled);
    std::printf("compared %d, joggled %d, fell back %d, worst relative error %.3g\n", compared,
                joggled, fell_back, worst);
}

}  // namespace
}  // namespace fcgrasp
