#pragma once
/// Generated test objects with exact inward normals, sampled uniformly by area: an ellipsoid, a
/// rounded box and a bent tube (the torus is in torus.hpp). They give the grasp search shapes
/// whose every normal is known exactly, unlike a mesh's faceted ones.
#include <array>
#include <cstdint>
#include <string>

#include "grasp/types.hpp"

namespace fcgrasp {

/// x²/a² + y²/b² + z²/c² = 1, centred at the origin.
struct EllipsoidParams {
    std::array<double, 3> semi_axes_m{0.06, 0.04, 0.025};  ///< a, b, c: finite, > 0
    void validate() const;  ///< throws InputError("semi_axes_m", ...)
};

/// The points within `radius_m` of the box |x| <= hx, |y| <= hy, |z| <= hz (a box with rounded
/// edges and corners: 6 flat faces, 12 quarter cylinders, 8 eighth spheres).
struct RoundedBoxParams {
    std::array<double, 3> half_extents_m{0.04, 0.025, 0.015};  ///< of the inner box, >= 0
    double radius_m = 0.01;                                    ///< of the rounding, > 0
    void validate() const;
};

/// A tube of radius r about a circular arc of radius R in the xy plane, from angle 0 to
/// `bend_deg` about the z axis, closed by two hemispherical caps.
struct BentTubeParams {
    double bend_radius_m = 0.08;  ///< R, > tube_radius_m
    double tube_radius_m = 0.02;  ///< r, > 0
    double bend_deg = 180.0;      ///< (0, 300]: the caps must not meet
    void validate() const;
};

/// `count` points (>= 1) uniformly distributed by area on the surface, with unit normals into
/// the object, the same for the same seed on every toolchain. Throw InputError naming the field.
SurfacePoints sample_ellipsoid(const EllipsoidParams& params, int count, std::uint64_t seed);
SurfacePoints sample_rounded_box(const RoundedBoxParams& params, int count, std::uint64_t seed);
SurfacePoints sample_bent_tube(const BentTubeParams& params, int count, std::uint64_t seed);

/// The shapes `fcgrasp sample` knows by name, for its help and its message.
inline constexpr const char* kAnalyticShapes = "torus, ellipsoid, rounded_box, bent_tube";

}  // namespace fcgrasp
