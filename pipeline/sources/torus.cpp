#include "pipeline/sources/torus.hpp"

#include <charconv>
#include <cmath>
#include <random>
#include <string>

#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Built from the raw 53 high bits because std::uniform_real_distribution's output is left to the
// standard library, and a seed must give the same points with every toolchain.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Shortest text that reads back as the same double, so messages neither hide nor invent digits.
std::string format_value(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

void require_positive_finite(const char* name, double value) {
    if (!std::isfinite(value) || !(value > 0.0)) {
        throw InputError(name, "= " + format_value(value) + " must be a finite number > 0");
    }
}

}  // namespace

void TorusParams::validate() const {
    require_positive_finite("major_radius_m", major_radius_m);
    require_positive_finite("minor_radius_m", minor_radius_m);
    if (!(major_radius_m > minor_radius_m)) {
        throw InputError("major_radius_m", "= " + format_value(major_radius_m) +
                                               " must be greater than minor_radius_m = " +
                                               format_value(minor_radius_m) +
                                               " (else the torus self-intersects)");
    }
    if (count < 1) {
        throw InputError("count", "= " + std::to_string(count) + " must be >= 1");
    }
}

SurfacePoints sample_torus(const TorusParams& params) {
    params.validate();
    const double big_r = params.major_radius_m;
    const double small_r = params.minor_radius_m;

    std::mt19937_64 rng(params.seed);
    SurfacePoints out;
    out.positions.reserve(static_cast<std::size_t>(params.count));
    out.normals.reserve(static_cast<std::size_t>(params.count));
    for (int i = 0; i < params.count; ++i) {
        const double u = kTwoPi * uniform01(rng);
        // The area element is (R + r cos v) du dv, so v is drawn by rejection against its maximum
        // R + r; the acceptance rate is R / (R + r) >= 1/2 because R > r.
        double v = 0.0;
        double cos_v = 0.0;
        for (;;) {
            v = kTwoPi * uniform01(rng);
            cos_v = std::cos(v);
            if (uniform01(rng) * (big_r + small_r) < big_r + small_r * cos_v) break;
        }
        const double sin_v = std::sin(v);
        const double cos_u = std::cos(u);
        const double sin_u = std::sin(u);
        const Eigen::Vector3d outward(cos_v * cos_u, cos_v * sin_u, sin_v);
        const double ring = big_r + small_r * cos_v;
        out.positions.emplace_back(ring * cos_u, ring * sin_u, small_r * sin_v);
        out.normals.push_back(-outward);
    }
    return out;
}

}  // namespace fcgrasp
