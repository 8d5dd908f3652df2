#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "grasp/error.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

TorusParams make_params(double major, double minor, int count, std::uint64_t seed) {
    TorusParams params;
    params.major_radius_m = major;
    params.minor_radius_m = minor;
    params.count = count;
    params.seed = seed;
    return params;
}

TEST(Torus, PointsLieOnTheSurface) {
    const TorusParams params = make_params(0.1, 0.05, 5000, 7);
    const SurfacePoints points = sample_torus(params);
    ASSERT_EQ(points.size(), 5000u);
    ASSERT_EQ(points.normals.size(), 5000u);
    for (const auto& p : points.positions) {
        const double ring = std::hypot(p.x(), p.y()) - params.major_radius_m;
        EXPECT_NEAR(ring * ring + p.z() * p.z(), params.minor_radius_m * params.minor_radius_m,
                    1e-12);
    }
}

TEST(Torus, NormalsAreUnitAndPointAtTheTubeCentre) {
    const TorusParams params = make_params(0.3, 0.07, 3000, 11);
    const SurfacePoints points = sample_torus(params);
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d& n = points.normals[i];
        EXPECT_NEAR(n.norm(), 1.0, 1e-12);
        // Stepping r along an inward normal reaches the tube's centre circle.
        const Eigen::Vector3d centre = points.positions[i] + params.minor_radius_m * n;
        EXPECT_NEAR(centre.z(), 0.0, 1e-12);
        EXPECT_NEAR(std::hypot(centre.x(), centre.y()), params.major_radius_m, 1e-12);
    }
}

TEST(Torus, OuterHalfGetsItsShareOfTheArea) {
    // Area on the outer half (cos v > 0) over the total:
    //   integral_{-pi/2}^{pi/2} (R + r cos v) dv / integral_0^{2 pi} (R + r cos v) dv
    //   = (pi R + 2 r) / (2 pi R).
    // Uniform v without the area weight would give 1/2.
    const double big_r = 0.1;
    const double small_r = 0.05;
    const int n = 20000;
    const SurfacePoints points = sample_torus(make_params(big_r, small_r, n, 3));
    int outer = 0;
    for (const auto& p : points.positions) {
        if (std::hypot(p.x(), p.y()) > big_r) ++outer;
    }
    const double expected = (kPi * big_r + 2.0 * small_r) / (2.0 * kPi * big_r);
    const double sigma = std::sqrt(expected * (1.0 - expected) / n);
    EXPECT_NEAR(static_cast<double>(outer) / n, expected, 3.0 * sigma);
}

TEST(Torus, AngleAboutTheAxisIsUniform) {
    // Each quadrant of u holds a quarter of the area.
    const int n = 20000;
    const SurfacePoints points = sample_torus(make_params(0.1, 0.05, n, 5));
    int counts[4] = {0, 0, 0, 0};
    for (const auto& p : points.positions) {
        counts[(p.x() >= 0 ? 0 : 1) + (p.y() >= 0 ? 0 : 2)]++;
    }
    const double sigma = std::sqrt(0.25 * 0.75 / n);
    for (int count : counts) EXPECT_NEAR(static_cast<double>(count) / n, 0.25, 3.0 * sigma);
}

TEST(Torus, SameSeedSamePointsDifferentSeedDifferentPoints) {
    const SurfacePoints a = sample_torus(make_params(0.1, 0.05, 200, 42));
    const SurfacePoints b = sample_torus(make_params(0.1, 0.05, 200, 42));
    const SurfacePoints c = sample_torus(make_params(0.1, 0.05, 200, 43));
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a.positions[i], b.positions[i]);
        EXPECT_EQ(a.normals[i], b.normals[i]);
    }
    int equal = 0;
    for (std::size_t i = 0; i < a.size(); ++i) equal += a.positions[i] == c.positions[i];
    EXPECT_EQ(equal, 0);
}

TEST(Torus, SmallCountIsAPrefixOfTheSameStream) {
    const SurfacePoints few = sample_torus(make_params(0.1, 0.05, 10, 9));
    const SurfacePoints many = sample_torus(make_params(0.1, 0.05, 100, 9));
    for (std::size_t i = 0; i < few.size(); ++i) EXPECT_EQ(few.positions[i], many.positions[i]);
}

void expect_rejected(const TorusParams& params, const std::string& subject) {
    try {
        params.validate();
        ADD_FAILURE() << "validate() accepted a bad " << subject;
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), subject) << e.what();
    }
    EXPECT_THROW(sample_torus(params), InputError);
}

TEST(Torus, ValidateRejectsBadParameters) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    EXPECT_NO_THROW(make_params(0.1, 0.05, 1, 1).validate());
    expect_rejected(make_params(0.0, 0.05, 10, 1), "major_radius_m");
    expect_rejected(make_params(-0.1, 0.05, 10, 1), "major_radius_m");
    expect_rejected(make_params(nan, 0.05, 10, 1), "major_radius_m");
    expect_rejected(make_params(inf, 0.05, 10, 1), "major_radius_m");
    expect_rejected(make_params(0.1, 0.0, 10, 1), "minor_radius_m");
    expect_rejected(make_params(0.1, -0.01, 10, 1), "minor_radius_m");
    expect_rejected(make_params(0.1, nan, 10, 1), "minor_radius_m");
    expect_rejected(make_params(0.05, 0.05, 10, 1), "major_radius_m");  // R must exceed r
    expect_rejected(make_params(0.04, 0.05, 10, 1), "major_radius_m");
    expect_rejected(make_params(0.1, 0.05, 0, 1), "count");
    expect_rejected(make_params(0.1, 0.05, -3, 1), "count");
}

}  // namespace
}  // namespace fcgrasp
