// positively_spans and positively_spanning_4 (Section III-B/C) against hand-made cases and two
// oracles written independently of the implementation's pair-normal method.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

using Vectors = std::vector<Eigen::Vector3d>;

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double uniform(std::mt19937_64& rng, double lo, double hi) {
    return lo + (hi - lo) * uniform01(rng);
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    while (true) {
        const Eigen::Vector3d v(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
        const double n = v.norm();
        if (n > 0.1 && n <= 1.0) return v / n;
    }
}

Vectors axes() {
    return {Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
            -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
}

Vectors tetrahedron() {
    return {Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -1, -1).normalized(),
            Eigen::Vector3d(-1, 1, -1).normalized(), Eigen::Vector3d(-1, -1, 1).normalized()};
}

/// The paper's criterion (Section III-B) by brute force: the signed distance from the origin to
/// the boundary of the convex hull of the unit vectors, positive iff the origin is strictly
/// inside, i.e. iff the vectors positively span R^3. Facets are found by trying every triple.
/// Returns -inf when the points are all collinear (no facet).
double hull_depth_of_origin(const Vectors& vectors) {
    Vectors u;
    for (const auto& v : vectors) u.push_back(v.normalized());
    const std::size_t n = u.size();
    double depth = std::numeric_limits<double>::infinity();
    bool any_facet = false;
    for (std::size_t a = 0; a < n; ++a) {
        for (std::size_t b = a + 1; b < n; ++b) {
            for (std::size_t c = b + 1; c < n; ++c) {
                Eigen::Vector3d w = (u[b] - u[a]).cross(u[c] - u[a]);
                if (w.norm() < 1e-9) continue;
                w.normalize();
                const double offset = w.dot(u[a]);
                double lo = 0.0, hi = 0.0;
                for (const auto& p : u) {
                    lo = std::min(lo, w.dot(p) - offset);
                    hi = std::max(hi, w.dot(p) - offset);
                }
                constexpr double kFlat = 1e-12;
                if (hi <= kFlat) {  // hull on the side w·x <= offset: the origin is offset deep
                    any_facet = true;
                    depth = std::min(depth, offset);
                }
                if (lo >= -kFlat) {  // hull on the side w·x >= offset
                    any_facet = true;
                    depth = std::min(depth, -offset);
                }
            }
        }
    }
    return any_facet ? depth : -std::numeric_limits<double>::infinity();
}

/// The sampling oracle: max over the sampled unit u of min_i u·v_i/|v_i|. A value > 0 is a
/// witness u of a closed half-space holding every vector (so they do not span); a spanning set
/// whose hull contains a ball of radius r around the origin gives a value <= -r.
double best_half_space(const Vectors& vectors, const Vectors& directions) {
    double best = -std::numeric_limits<double>::infinity();
    for (const auto& u : directions) {
        double worst = std::numeric_limits<double>::infinity();
        for (const auto& v : vectors) worst = std::min(worst, u.dot(v) / v.norm());
        best = std::max(best, worst);
    }
    return best;
}

TEST(SpanningOracle, HullDepthOfKnownSets) {
    // The octahedron's faces are at distance 1/sqrt(3), the regular tetrahedron's at 1/3.
    EXPECT_NEAR(hull_depth_of_origin(axes()), 1.0 / std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(hull_depth_of_origin(tetrahedron()), 1.0 / 3.0, 1e-12);
    Vectors half = tetrahedron();
    half[3] = -half[3];
    EXPECT_LT(hull_depth_of_origin(half), -0.1);
    EXPECT_LE(hull_depth_of_origin({Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                    Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()}),
              0.0);
}

TEST(PositivelySpans, SixAxesSpan) { EXPECT_TRUE(positively_spans(axes())); }

TEST(PositivelySpans, AnyFiveAxesDoNot) {
    const Vectors all = axes();
    for (std::size_t skip = 0; skip < all.size(); ++skip) {
        Vectors five;
        for (std::size_t i = 0; i < all.size(); ++i)
            if (i != skip) five.push_back(all[i]);
        EXPECT_FALSE(positively_spans(five)) << "without axis " << skip;
    }
}

TEST(PositivelySpans, RegularTetrahedronSpans) { EXPECT_TRUE(positively_spans(tetrahedron())); }

TEST(PositivelySpans, TetrahedronWithOneVectorInTheOthersHalfSpaceDoesNot) {
    Vectors v = tetrahedron();
    // (1,1,1) replaced by a vector in the open half-space u·x > 0, u = -(1,1,1), which already
    // holds the other three.
    v[0] = Eigen::Vector3d(-1.0, -1.0, 0.5).normalized();
    const Eigen::Vector3d u(-1.0, -1.0, -1.0);
    for (const auto& x : v) ASSERT_GE(u.dot(x), 0.0);
    EXPECT_FALSE(positively_spans(v));
    // Replaced by a vector on the boundary plane u·x = 0 of that half-space (closed: still not).
    v[0] = Eigen::Vector3d(1.0, -1.0, 0.0).normalized();
    EXPECT_FALSE(positively_spans(v));
}

TEST(PositivelySpans, CoplanarVectorsDoNotEvenIfTheySpanThePlane) {
    // Six directions evenly spaced in a tilted plane: they positively span that plane only.
    const Eigen::Vector3d e1 = Eigen::Vector3d(1, 2, 0).normalized();
    const Eigen::Vector3d e2 = Eigen::Vector3d(0, 0.3, 1).cross(e1).normalized();
    Vectors v;
    for (int k = 0; k < 6; ++k) {
        const double a = k * 3.14159265358979323846 / 3.0;
        v.push_back(std::cos(a) * e1 + std::sin(a) * e2);
    }
    EXPECT_FALSE(positively_spans(v));
    Vectors square{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                   -Eigen::Vector3d::UnitY()};
    EXPECT_FALSE(positively_spans(square));
}

TEST(PositivelySpans, CollinearVectorsDoNot) {
    const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
    EXPECT_FALSE(positively_spans({d, -d, 2.0 * d, -0.5 * d, d}));
}

TEST(PositivelySpans, RandomHemisphereDoesNot) {
    std::mt19937_64 rng(11);
    for (int trial = 0; trial < 50; ++trial) {
        Vectors v;
        while (v.size() < 40) {
            const Eigen::Vector3d u = random_unit(rng);
            if (u.z() > 0.01) v.push_back(u);
        }
        EXPECT_FALSE(positively_spans(v)) << "trial " << trial;
    }
}

TEST(PositivelySpans, ClosedHemisphereWithVectorsOnItsBoundaryDoesNot) {
    // A third of the vectors exactly on the boundary plane (spanning it), the rest strictly above:
    // all in a closed half-space. Small and large n (n > 16 takes a shortcut first).
    std::mt19937_64 rng(14);
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 6 + static_cast<int>(rng() % 40);
        const Eigen::Matrix3d rotation =
            Eigen::AngleAxisd(uniform(rng, 0.0, 6.0), random_unit(rng)).toRotationMatrix();
        Vectors v;
        for (int i = 0; i < n; ++i) {
            const double a = uniform(rng, 0.0, 2.0 * 3.14159265358979323846);
            const double z = i % 3 == 0 ? 0.0 : uniform(rng, 0.0, 1.0);
            const double r = std::sqrt(1.0 - z * z);
            const Eigen::Vector3d x(r * std::cos(a), r * std::sin(a), z);
            v.push_back(trial % 2 == 0 ? x : Eigen::Vector3d(rotation * x));
        }
        EXPECT_FALSE(positively_spans(v)) << "trial " << trial << ", n = " << n;
    }
}

TEST(PositivelySpans, RandomSphereSpans) {
    std::mt19937_64 rng(12);
    for (int trial = 0; trial < 50; ++trial) {
        Vectors v;
        for (int i = 0; i < 50; ++i) v.push_back(random_unit(rng));
        // 50 uniform directions all in one hemisphere has probability ~50^2 / 2^49: none here.
        ASSERT_GT(hull_depth_of_origin(v), 0.0) << "oracle disagrees, trial " << trial;
        EXPECT_TRUE(positively_spans(v)) << "trial " << trial;
    }
}

TEST(PositivelySpans, FewerThanFourNeverSpan) {
    const Vectors t = tetrahedron();
    EXPECT_FALSE(positively_spans({}));
    EXPECT_FALSE(positively_spans({t[0]}));
    EXPECT_FALSE(positively_spans({t[0], t[1]}));
    EXPECT_FALSE(positively_spans({t[0], t[1], t[2]}));
    EXPECT_FALSE(positively_spans({t[0], -t[0], t[1]}));
}

TEST(PositivelySpans, PositiveScalingChangesNothing) {
    std::mt19937_64 rng(13);
    int spanning = 0, not_spanning = 0;
    for (int trial = 0; trial < 300; ++trial) {
        Vectors v;
        const int n = 4 + static_cast<int>(rng() % 6);
        const Eigen::Vector3d bias = 0.8 * random_unit(rng);
        for (int i = 0; i < n; ++i) v.push_back((random_unit(rng) + bias).normalized());
        if (std::abs(hull_depth_of_origin(v)) < 1e-6) continue;
        const bool expected = positively_spans(v);
        (expected ? spanning : not_spanning)++;
        Vectors scaled = v;
        for (auto& x : scaled) x *= std::exp(uniform(rng, -5.0, 5.0));
        EXPECT_EQ(positively_spans(scaled), expected) << "trial " << trial;
    }
    EXPECT_GT(spanning, 30);
    EXPECT_GT(not_spanning, 30);
}

TEST(PositivelySpans, AgreesWithConvexHullAndSamplingOracles) {
    std::mt19937_64 rng(2024);
    // 20000 fixed random probe normals for the sampling oracle.
    Vectors probes;
    for (int i = 0; i < 20000; ++i) probes.push_back(random_unit(rng));
    int spanning = 0, not_spanning = 0, skipped = 0, witnessed = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const int n = 4 + static_cast<int>(rng() % 6);
        // Two thirds are biased towards a random direction, so both outcomes are common.
        const double bias_length = trial % 3 == 0 ? 0.0 : uniform(rng, 0.0, 1.2);
        const Eigen::Vector3d bias = bias_length * random_unit(rng);
        Vectors v;
        for (int i = 0; i < n; ++i)
            v.push_back(uniform(rng, 0.5, 2.0) * (random_unit(rng) + bias).normalized());
        const double depth = hull_depth_of_origin(v);
        if (std::abs(depth) < 1e-6) {
            ++skipped;
            continue;
        }
        const bool spans = depth > 0.0;
        (spans ? spanning : not_spanning)++;
        EXPECT_EQ(positively_spans(v), spans)
            << "trial " << trial << ", n = " << n << ", hull depth of the origin " << depth;
        // The sampling oracle must agree with the hull oracle wherever it is conclusive.
        const double witness = best_half_space(v, probes);
        if (spans) {
            EXPECT_LE(witness, -depth + 1e-12) << "a probe u has every u·v >= 0, trial " << trial;
        } else if (witness > 1e-6) {
            ++witnessed;
            EXPECT_FALSE(positively_spans(v)) << "trial " << trial;
        }
    }
    EXPECT_GT(spanning, 400);
    EXPECT_GT(not_spanning, 400);
    EXPECT_GT(witnessed, 300);  // most non-spanning sets leave a half-space a probe finds
    EXPECT_LT(skipped, 20);
}

TEST(PositivelySpans, AgreesWithConvexHullOracleOnLargerSets) {
    // n > 16 takes another path (a subset of extreme vectors is tried first).
    std::mt19937_64 rng(2025);
    int spanning = 0, not_spanning = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const int n = 17 + static_cast<int>(rng() % 24);
        Vectors v;
        if (trial % 4 == 3) {
            // A hemisphere plus one vector just past its boundary plane: spans, barely.
            const Eigen::Vector3d axis = random_unit(rng);
            while (static_cast<int>(v.size()) < n - 1) {
                const Eigen::Vector3d u = random_unit(rng);
                v.push_back(u.dot(axis) > 0.0 ? u : Eigen::Vector3d(-u));
            }
            Eigen::Vector3d w = random_unit(rng);
            w = (w - w.dot(axis) * axis).normalized();
            v.push_back((w - uniform(rng, 0.0, 0.2) * axis).normalized());
        } else {
            const Eigen::Vector3d bias = uniform(rng, 0.5, 3.0) * random_unit(rng);
            for (int i = 0; i < n; ++i)
                v.push_back(uniform(rng, 0.5, 2.0) * (random_unit(rng) + bias).normalized());
        }
        std::shuffle(v.begin(), v.end(), rng);
        const double depth = hull_depth_of_origin(v);
        if (std::abs(depth) < 1e-6) continue;
        const bool spans = depth > 0.0;
        (spans ? spanning : not_spanning)++;
        EXPECT_EQ(positively_spans(v), spans)
            << "trial " << trial << ", n = " << n << ", hull depth of the origin " << depth;
    }
    EXPECT_GT(spanning, 60);
    EXPECT_GT(not_spanning, 60);
}

TEST(PositivelySpanning4, LambdaIsAPositiveNullVectorSummingToOne) {
    std::mt19937_64 rng(31);
    int accepted = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        Vectors v;
        for (int i = 0; i < 4; ++i) v.push_back(uniform(rng, 0.2, 3.0) * random_unit(rng));
        Eigen::Vector4d lambda = Eigen::Vector4d::Constant(-7.0);
        if (!positively_spanning_4(v[0], v[1], v[2], v[3], &lambda)) continue;
        ++accepted;
        EXPECT_NEAR(lambda.sum(), 1.0, 1e-12);
        EXPECT_GT(lambda.minCoeff(), 0.0);
        const Eigen::Vector3d residual =
            lambda[0] * v[0] + lambda[1] * v[1] + lambda[2] * v[2] + lambda[3] * v[3];
        EXPECT_LT(residual.norm(), 1e-12) << "trial " << trial;
    }
    // Four uniform directions positively span R^3 with probability 1/8.
    EXPECT_GT(accepted, 250);
    EXPECT_LT(accepted, 500);
}

TEST(PositivelySpanning4, RegularTetrahedronHasEqualLambdas) {
    const Vectors t = tetrahedron();
    Eigen::Vector4d lambda;
    ASSERT_TRUE(positively_spanning_4(t[0], t[1], t[2], t[3], &lambda));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(lambda[i], 0.25, 1e-15);
    EXPECT_TRUE(positively_spanning_4(t[0], t[1], t[2], t[3]));  // lambda output is optional
}

TEST(PositivelySpanning4, RejectsDegenerateAndHalfSpaceSets) {
    const Vectors t = tetrahedron();
    const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY();
    EXPECT_FALSE(positively_spanning_4(x, -x, y, -y));               // coplanar
    EXPECT_FALSE(positively_spanning_4(t[0], t[0], t[1], t[2]));     // a repeated vector
    EXPECT_FALSE(positively_spanning_4(t[0], t[1], t[2], -t[3]));    // a half-space
    EXPECT_TRUE(positively_spanning_4(-t[0], -t[1], -t[2], -t[3]));  // -T spans too
}

TEST(PositivelySpanning4, AgreesWithPositivelySpansOnFourVectors) {
    std::mt19937_64 rng(32);
    int spanning = 0, not_spanning = 0;
    for (int trial = 0; trial < 5000; ++trial) {
        Vectors v;
        for (int i = 0; i < 4; ++i) v.push_back(uniform(rng, 0.2, 3.0) * random_unit(rng));
        if (std::abs(hull_depth_of_origin(v)) < 1e-6) continue;
        const bool expected = positively_spans(v);
        (expected ? spanning : not_spanning)++;
        EXPECT_EQ(positively_spanning_4(v[0], v[1], v[2], v[3]), expected) << "trial " << trial;
        // The order of the arguments does not matter.
        EXPECT_EQ(positively_spanning_4(v[2], v[0], v[3], v[1]), expected) << "trial " << trial;
    }
    EXPECT_GT(spanning, 400);
    EXPECT_GT(not_spanning, 3000);
}

}  // namespace
}  // namespace fcgrasp
