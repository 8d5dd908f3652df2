#pragma once
/// Generated source: points sampled uniformly by area on a torus, with exact inward normals.
#include <cstdint>

#include "grasp/types.hpp"

namespace fcgrasp {

/// A torus about the z axis, centred at the origin.
struct TorusParams {
    double major_radius_m = 0.10;  ///< R: distance from the axis to the tube's centre, > minor
    double minor_radius_m =
        0.05;                ///< r: tube radius, > 0 (default R = 2r, as in the paper's figure)
    int count = 1200;        ///< number of points, >= 1
    std::uint64_t seed = 1;  ///< a new sample per seed
    void validate() const;   ///< throws InputError naming the field
};

/// `count` points uniformly distributed by surface area, unit normals pointing into the tube.
SurfacePoints sample_torus(const TorusParams& params);

}  // namespace fcgrasp
