// find_equilibrium_grasps (Section III-C): the range search, the direct method and brute force
// return the same 4-sets, including at the poles and across the α = 0 = 2π seam.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "grasp/enumeration.hpp"
#include "grasp/error.hpp"
#include "grasp/spanning.hpp"

namespace fcgrasp {
namespace {

using Vectors = std::vector<Eigen::Vector3d>;
using Quad = std::array<std::uint32_t, 4>;

constexpr double kPi = 3.14159265358979323846;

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

/// The unit vector with azimuth α and polar angle β (Section III-C's parameterization).
Eigen::Vector3d from_angles(double alpha, double beta) {
    return {std::sin(beta) * std::cos(alpha), std::sin(beta) * std::sin(alpha), std::cos(beta)};
}

/// Unit vector with z in [z_lo, z_hi] and uniform azimuth (uniform on that zone of the sphere).
Eigen::Vector3d random_in_zone(std::mt19937_64& rng, double z_lo, double z_hi) {
    const double z = uniform(rng, z_lo, z_hi), a = uniform(rng, 0.0, 2.0 * kPi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return {r * std::cos(a), r * std::sin(a), z};
}

std::vector<SpanningQuad> run(const Vectors& v, EnumerationMethod method) {
    EnumerationWorkspace workspace;
    std::vector<SpanningQuad> out;
    find_equilibrium_grasps(v, method, workspace, out);
    return out;
}

std::vector<Quad> sorted_quads(const std::vector<SpanningQuad>& quads) {
    std::vector<Quad> out;
    for (const auto& q : quads) out.push_back(q.local);
    std::sort(out.begin(), out.end());
    return out;
}

/// Checks each returned quad: ascending local indices, no repeats, a valid λ.
void check_quads(const Vectors& v, const std::vector<SpanningQuad>& quads, const char* method) {
    std::set<Quad> seen;
    for (const auto& q : quads) {
        for (int k = 0; k < 4; ++k) ASSERT_LT(q.local[k], v.size()) << method;
        EXPECT_TRUE(q.local[0] < q.local[1] && q.local[1] < q.local[2] && q.local[2] < q.local[3])
            << method << ": indices not ascending";
        EXPECT_TRUE(seen.insert(q.local).second) << method << ": a quad is listed twice";
        EXPECT_GT(q.lambda.minCoeff(), 0.0) << method;
        EXPECT_NEAR(q.lambda.sum(), 1.0, 1e-12) << method;
        Eigen::Vector3d residual = Eigen::Vector3d::Zero();
        for (int k = 0; k < 4; ++k) residual += q.lambda[k] * v[q.local[k]];
        EXPECT_LT(residual.norm(), 1e-12) << method;
    }
}

/// Runs the three methods; expects identical quad sets and valid quads. Returns the set.
std::vector<Quad> check_methods_agree(const Vectors& v, const std::string& label) {
    SCOPED_TRACE(label);
    const auto brute = run(v, EnumerationMethod::kBruteForce);
    const auto direct = run(v, EnumerationMethod::kDirect);
    const auto range = run(v, EnumerationMethod::kRangeSearch);
    check_quads(v, brute, "brute-force");
    check_quads(v, direct, "direct");
    check_quads(v, range, "range-search");
    const std::vector<Quad> expected = sorted_quads(brute);
    EXPECT_EQ(sorted_quads(direct), expected) << "direct differs from brute force";
    const std::vector<Quad> got = sorted_quads(range);
    EXPECT_EQ(got, expected) << "range search differs from brute force";
    if (got != expected) {
        std::vector<Quad> missing, extra;
        std::set_difference(expected.begin(), expected.end(), got.begin(), got.end(),
                            std::back_inserter(missing));
        std::set_difference(got.begin(), got.end(), expected.begin(), expected.end(),
                            std::back_inserter(extra));
        for (const Quad& q : missing)
            ADD_FAILURE() << "range search misses {" << q[0] << "," << q[1] << "," << q[2] << ","
                          << q[3] << "}";
        for (const Quad& q : extra)
            ADD_FAILURE() << "range search adds {" << q[0] << "," << q[1] << "," << q[2] << ","
                          << q[3] << "}";
    }
    return expected;
}

/// Independent check of brute force on clearly decided 4-sets (first three well conditioned): a
/// 4-set whose null vector has all coefficients of one sign, each above 1e-6 of its L1 norm, is
/// listed; one whose null vector has a coefficient of the other sign beyond 1e-6 is not.
void check_against_half_space_oracle(const Vectors& v, const std::vector<Quad>& listed) {
    const std::set<Quad> set(listed.begin(), listed.end());
    const auto n = static_cast<std::uint32_t>(v.size());
    for (std::uint32_t a = 0; a < n; ++a)
        for (std::uint32_t b = a + 1; b < n; ++b)
            for (std::uint32_t c = b + 1; c < n; ++c)
                for (std::uint32_t d = c + 1; d < n; ++d) {
                    // Solve λ_d v_d = -(x v_a + y v_b + z v_c) with λ_d = 1 by Cramer's rule.
                    const Eigen::Vector3d &pa = v[a], &pb = v[b], &pc = v[c], &pd = v[d];
                    const double det = pa.dot(pb.cross(pc));
                    if (std::abs(det) < 1e-6) continue;
                    const Eigen::Vector3d r = -pd;
                    const double x = r.dot(pb.cross(pc)) / det;
                    const double y = pa.dot(r.cross(pc)) / det;
                    const double z = pa.dot(pb.cross(r)) / det;
                    // The null vector (x, y, z, 1) is unique: the 4-set spans iff x, y, z > 0.
                    const double margin =
                        std::min({x, y, z}) / (1.0 + std::abs(x) + std::abs(y) + std::abs(z));
                    const Quad q{a, b, c, d};
                    if (margin > 1e-6) {
                        EXPECT_TRUE(set.count(q)) << "spanning 4-set not listed";
                    } else if (margin < -1e-6) {
                        EXPECT_FALSE(set.count(q)) << "non-spanning 4-set listed";
                    }
                }
}

TEST(EnumerationMethod, NamesRoundTrip) {
    for (auto m : {EnumerationMethod::kRangeSearch, EnumerationMethod::kDirect,
                   EnumerationMethod::kBruteForce})
        EXPECT_EQ(parse_enumeration_method(to_string(m)), m);
    EXPECT_STREQ(to_string(EnumerationMethod::kRangeSearch), "range-search");
    EXPECT_STREQ(to_string(EnumerationMethod::kDirect), "direct");
    EXPECT_STREQ(to_string(EnumerationMethod::kBruteForce), "brute-force");
}

TEST(EnumerationMethod, UnknownNameThrowsInputError) {
    try {
        parse_enumeration_method("foo");
        FAIL() << "no exception";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "enumeration");
        EXPECT_NE(e.message().find("foo"), std::string::npos);
    }
    EXPECT_THROW(parse_enumeration_method(""), InputError);
    EXPECT_THROW(parse_enumeration_method("Direct"), InputError);
}

TEST(FindEquilibriumGrasps, OctahedronHasNoSpanningFourSet) {
    // A 4-subset of ±e1, ±e2, ±e3 leaves out two vectors. If they are a ± pair, the other four lie
    // in a coordinate plane; otherwise, say e_i and e_j are left out (up to signs), all four lie
    // in the closed half-space u·x >= 0 for u = -e_i - e_j. So no 4-subset positively spans.
    const Vectors v{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                    Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                    Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
    EXPECT_TRUE(check_methods_agree(v, "octahedron").empty());
}

TEST(FindEquilibriumGrasps, RegularTetrahedronHasExactlyOne) {
    const Vectors v{Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -1, -1).normalized(),
                    Eigen::Vector3d(-1, 1, -1).normalized(),
                    Eigen::Vector3d(-1, -1, 1).normalized()};
    const auto quads = check_methods_agree(v, "tetrahedron");
    ASSERT_EQ(quads.size(), 1u);
    EXPECT_EQ(quads[0], (Quad{0, 1, 2, 3}));
    // The same with one vertex at a pole and one on the seam (y = 0, x > 0).
    const double s = std::sqrt(8.0 / 9.0);
    Vectors polar{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(s, 0, -1.0 / 3.0),
                  from_angles(2.0 * kPi / 3.0, std::acos(-1.0 / 3.0)),
                  from_angles(4.0 * kPi / 3.0, std::acos(-1.0 / 3.0))};
    EXPECT_EQ(check_methods_agree(polar, "tetrahedron at the pole").size(), 1u);
    for (auto& x : polar) x = -x;
    EXPECT_EQ(check_methods_agree(polar, "tetrahedron at the south pole").size(), 1u);
}

TEST(FindEquilibriumGrasps, FewerThanFourVectorsGiveNothing) {
    const Vectors v{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
    for (auto m : {EnumerationMethod::kRangeSearch, EnumerationMethod::kDirect,
                   EnumerationMethod::kBruteForce}) {
        EXPECT_TRUE(run(v, m).empty());
        EXPECT_TRUE(run({}, m).empty());
    }
}

TEST(FindEquilibriumGrasps, AppendsToTheOutput) {
    std::mt19937_64 rng(3);
    Vectors v;
    for (int i = 0; i < 10; ++i) v.push_back(random_unit(rng));
    for (auto m : {EnumerationMethod::kRangeSearch, EnumerationMethod::kDirect,
                   EnumerationMethod::kBruteForce}) {
        EnumerationWorkspace ws;
        std::vector<SpanningQuad> out(1);
        out[0].local = {7, 7, 7, 7};
        find_equilibrium_grasps(v, m, ws, out);
        ASSERT_GE(out.size(), 2u) << to_string(m);
        EXPECT_EQ(out[0].local, (Quad{7, 7, 7, 7})) << to_string(m);
    }
}

TEST(FindEquilibriumGrasps, MethodsAgreeOnUniformRandomSets) {
    std::mt19937_64 rng(1001);
    std::size_t total = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const int n = 4 + static_cast<int>(rng() % 22);
        Vectors v;
        for (int i = 0; i < n; ++i) v.push_back(random_unit(rng));
        const auto quads = check_methods_agree(v, "uniform trial " + std::to_string(trial));
        if (trial % 10 == 0) check_against_half_space_oracle(v, quads);
        total += quads.size();
        if (HasFailure()) break;
    }
    EXPECT_GT(total, 10000u);
}

TEST(FindEquilibriumGrasps, MethodsAgreeNearThePoles) {
    std::mt19937_64 rng(1002);
    for (int trial = 0; trial < 60; ++trial) {
        Vectors v;
        const int polar = 6 + static_cast<int>(rng() % 12);
        // Many vectors within 18° of the north pole, many within 18° of the south pole (so the
        // inverses' triangles contain a pole), and a few elsewhere.
        for (int i = 0; i < polar; ++i)
            v.push_back(trial % 3 == 1 ? random_in_zone(rng, -1.0, -0.95)
                                       : random_in_zone(rng, 0.95, 1.0));
        if (trial % 3 == 2)
            for (int i = 0; i < polar; ++i) v.push_back(random_in_zone(rng, -1.0, -0.95));
        for (int i = 0; i < 3; ++i) v.push_back(random_unit(rng));
        std::shuffle(v.begin(), v.end(), rng);
        const auto quads = check_methods_agree(v, "polar trial " + std::to_string(trial));
        if (trial % 6 == 0) check_against_half_space_oracle(v, quads);
        if (HasFailure()) break;
    }
}

TEST(FindEquilibriumGrasps, MethodsAgreeAcrossTheSeam) {
    std::mt19937_64 rng(1003);
    for (int trial = 0; trial < 100; ++trial) {
        Vectors v;
        const int n = 6 + static_cast<int>(rng() % 16);
        // Azimuths within ±0.2 rad of +x, and within ±0.2 rad of -x (their inverses straddle the
        // seam), at any polar angle; a few anywhere.
        for (int i = 0; i < n; ++i) {
            const double centre = i % 2 == 0 ? 0.0 : kPi;
            v.push_back(
                from_angles(centre + uniform(rng, -0.2, 0.2), std::acos(uniform(rng, -1, 1))));
        }
        if (trial % 2 == 0)
            for (int i = 0; i < 2; ++i) v.push_back(random_unit(rng));
        const auto quads = check_methods_agree(v, "seam trial " + std::to_string(trial));
        if (trial % 10 == 0) check_against_half_space_oracle(v, quads);
        if (HasFailure()) break;
    }
}

TEST(FindEquilibriumGrasps, MethodsAgreeWithVectorsExactlyAtThePolesAndOnTheSeam) {
    std::mt19937_64 rng(1004);
    for (int trial = 0; trial < 100; ++trial) {
        Vectors v{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)};
        if (trial % 4 == 0) v.push_back(-Eigen::Vector3d(0, 0, 1));  // (-0, -0, -1): α = π?
        const int seam = 2 + static_cast<int>(rng() % 5);
        for (int i = 0; i < seam; ++i) {
            const double z = uniform(rng, -0.99, 0.99), x = std::sqrt(1.0 - z * z);
            // y = 0, y = -0 and y a hair below 0 (whose azimuth rounds to 2π).
            const double y = i % 3 == 0 ? 0.0 : (i % 3 == 1 ? -0.0 : -1e-17);
            v.push_back(Eigen::Vector3d(x, y, z).normalized());
            v.push_back(-Eigen::Vector3d(x, y, z).normalized());  // on the α = π half plane
        }
        const int others = 2 + static_cast<int>(rng() % 8);
        for (int i = 0; i < others; ++i) v.push_back(random_unit(rng));
        std::shuffle(v.begin(), v.end(), rng);
        check_methods_agree(v, "exact pole/seam trial " + std::to_string(trial));
        if (HasFailure()) break;
    }
}

TEST(FindEquilibriumGrasps, MethodsAgreeWithDuplicateVectors) {
    std::mt19937_64 rng(1005);
    for (int trial = 0; trial < 100; ++trial) {
        Vectors v;
        const int n = 4 + static_cast<int>(rng() % 10);
        for (int i = 0; i < n; ++i) v.push_back(random_unit(rng));
        const int copies = 1 + static_cast<int>(rng() % 6);
        for (int i = 0; i < copies; ++i) v.push_back(v[rng() % v.size()]);
        if (trial % 5 == 0)
            v.push_back(Eigen::Vector3d(0, 0, 1)), v.push_back(Eigen::Vector3d(0, 0, 1));
        std::shuffle(v.begin(), v.end(), rng);
        const auto quads = check_methods_agree(v, "duplicates trial " + std::to_string(trial));
        // A 4-set with a repeated vector never positively spans R^3.
        for (const Quad& q : quads)
            for (int a = 0; a < 4; ++a)
                for (int b = a + 1; b < 4; ++b) EXPECT_NE(v[q[a]], v[q[b]]);
        if (HasFailure()) break;
    }
}

TEST(FindEquilibriumGrasps, RangeSearchCountMatchesOnLargerSets) {
    // Larger sets, like the M of a dense cell, to exercise deeper range trees.
    std::mt19937_64 rng(1006);
    for (int trial = 0; trial < 4; ++trial) {
        Vectors v;
        for (int i = 0; i < 40; ++i) v.push_back(random_unit(rng));
        check_methods_agree(v, "n = 40 trial " + std::to_string(trial));
    }
}

}  // namespace
}  // namespace fcgrasp
