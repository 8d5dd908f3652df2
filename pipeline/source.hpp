#pragma once
/// Builds the cloud of a configured `source:` (pcd, ply, mesh, depth, torus).
#include <yaml-cpp/yaml.h>

#include <cstddef>

#include "filters/cloud.hpp"

namespace fcgrasp {

struct SourceResult {
    Cloud cloud;
    std::size_t dropped_non_finite = 0;  ///< points with a non-finite coordinate, dropped
};

/// Reads the source described by `source` (paths already resolved). Units: `units: mm` scales
/// coordinates to metres on load. Throws InputError naming the file or key.
SourceResult load_source(const YAML::Node& source);

}  // namespace fcgrasp
