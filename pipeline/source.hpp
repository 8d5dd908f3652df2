#pragma once
/// Builds the cloud of a configured `source:` (pcd, ply, mesh, depth, torus).
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geometry/cloud.hpp"

namespace fcgrasp {

/// What the runner may ask the source to do at the pixel.
struct SourceOptions {
    /// For a depth source: apply this range along the optical axis during back-projection (the
    /// pipeline's first stage is depth_range with these bounds).
    std::optional<std::pair<double, double>> depth_range_m;
};

struct SourceResult {
    Cloud cloud;                         ///< finite points only
    std::size_t dropped_non_finite = 0;  ///< points with a non-finite coordinate, dropped
    std::size_t holes = 0;               ///< invalid pixels or points of organised inputs, dropped
    /// The depth images of a depth source, one per sensor (for the pipeline context).
    std::vector<DepthImage> depth_images;
    /// The source's `object_mask:` (depth images and organised scans), checked against the
    /// image size.
    std::optional<LabelImage> object_mask;
    /// Set when SourceOptions::depth_range_m was applied: what it dropped.
    std::optional<std::pair<std::size_t, std::size_t>> depth_range_dropped;  ///< near, far
    std::size_t dropped_degenerate_faces = 0;  ///< mesh faces of zero area, never sampled
    /// A mesh source's triangles (metres), for the hand's collision test (issue 27).
    std::shared_ptr<const TriangleMesh> mesh;
    /// Why the cloud is empty for a valid input (e.g. every mesh face has zero area), else "".
    std::string empty_reason;
};

/// What `source.type` may be, for messages.
inline constexpr const char* kSourceTypes = "a source type (pcd, ply, mesh, depth or torus)";

/// Checks the kind of every value of the map `source` without reading any file: paths are
/// strings, poses lists of numbers, `scans` and `frames` lists of maps, `intrinsics` a path or a
/// map, keys are names. Throws InputError naming the full key ("source.frames[2].depth") and,
/// when the YAML knows it, its line. Which keys a source type accepts is load_source's check.
void check_source_values(const YAML::Node& source);

/// True when `source` is read as a mesh: `type: mesh`, or `type: pcd|ply` whose `path:` is a
/// `.ply` declaring faces (`element face N`, N > 0). Reads that PLY's header only; throws
/// InputError(path, ...) if it is missing or not a PLY.
bool source_is_mesh(const YAML::Node& source);

/// Reads the source described by `source` (paths already resolved). Units: `units: mm` scales
/// coordinates to metres on load. `type: pcd|ply` with `path:` a PLY with faces is a mesh: sampled
/// by area to `count` points (default 1200, `seed` 1) with inward normals from the winding, as
/// `type: mesh`; a PLY without faces is a scan. Throws InputError naming the file or key.
SourceResult load_source(const YAML::Node& source, const SourceOptions& options = {});

}  // namespace fcgrasp
