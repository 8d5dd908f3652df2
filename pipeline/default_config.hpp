#pragma once
/// `fcgrasp run SCAN`: a default pipeline chosen from the file, with sizes relative to the
/// object's bounding box so that the same defaults work in metres and in millimetres.
#include <optional>
#include <string>
#include <vector>

#include "pipeline/config.hpp"

namespace fcgrasp {

struct DefaultPipelineOptions {
    std::string intrinsics;  ///< depth images: the intrinsics file (ROS CameraInfo YAML or JSON)
    std::string units;       ///< m | mm | "" (auto: a bounding box over 5 m means millimetres)
    int count = 1200;        ///< points given to the search (at most: fewer when fewer exist)
    /// Depth images: depth units per metre (1000 = millimetres, 5000 = TUM); 0 = from the
    /// intrinsics file (BOP camera.json depth_scale, PCL grabber XML), else millimetres.
    double depth_units_per_m = 0.0;
    std::string output_dir;  ///< output.dir of the config ("" = out/<file stem>)
    /// Single views (depth images, single-view scans): complete the unseen side by symmetry
    /// (complete_symmetry after orient_normals); `fcgrasp run --no-complete` sets it false.
    bool complete = true;
};

struct DefaultPipeline {
    std::string yaml;  ///< the configuration, as a user would write it
    std::string kind;  ///< "mesh", "scan" (several views) or "single view" (a depth image, too)
    std::string note;  ///< one line for the user: what was chosen and why
};

/// Looks at `scan_path` (extension, PLY faces, bounding box) and writes a pipeline for it:
/// - mesh (OBJ, STL, PLY with faces): sampled by area to `count` points, normals from the faces;
/// - scan (PCD, PLY without faces): voxel grid of 1/100 of the bounding-box diagonal, statistical
///   outlier removal, normals from 16 neighbours, oriented by ray casting, `count` points;
/// - depth (PNG, TIFF; needs `intrinsics`): range 0.2 to 3 m, table plane removed, 4 mm voxel
///   grid, the largest cluster, normals oriented away from the camera, `count` points.
/// Throws InputError(scan_path, ...) for an unknown extension or a depth image without
/// intrinsics.
DefaultPipeline default_pipeline(const std::string& scan_path,
                                 const DefaultPipelineOptions& options);

/// What `fcgrasp run INPUT` (and each item of `fcgrasp batch`) runs.
/// The objects a user names on `fcgrasp run` (and in batch manifests and fcgrasp.run): each
/// becomes overrides of segment_objects' keys and the source's object_mask.
struct ObjectChoice {
    std::string pick_pixel;   ///< "U,V": the object under that pixel (column, row)
    std::string pick_point;   ///< "X,Y,Z": the object nearest that world point, metres
    std::string object_mask;  ///< a detector's label image (PNG), each non-zero value an object
    std::optional<int> max_objects;  ///< the largest N objects (none: segment_objects' default)
};

/// The overrides (`--set` assignments) of `choice`. Throws InputError naming the option for a
/// malformed value ("--pick-pixel", "'a,b' must be U,V ...") or a missing mask file.
std::vector<std::string> object_choice_overrides(const ObjectChoice& choice);

struct RunInput {
    std::string input;                   ///< a pipeline YAML, or a scan, mesh or depth image
    std::vector<std::string> overrides;  ///< KEY=VALUE overrides in order (a later one wins)
    /// The default pipeline of a file; for a config only `complete` counts (false drops the
    /// config's complete_symmetry stages).
    DefaultPipelineOptions defaults;
};

/// True for a pipeline config (.yaml, .yml), false for a data file.
bool is_pipeline_config(const std::string& path);

/// The configuration `fcgrasp run` builds for `in`: the config file loaded with the overrides, or
/// the file's default pipeline (output.empty_result = reason) with them, relative paths against
/// the current folder. `note`, when given, receives the default pipeline's one line on what was
/// chosen ("" for a config). Throws InputError as load_pipeline_config and default_pipeline do.
PipelineConfig run_input_config(const RunInput& in, std::string* note = nullptr);

}  // namespace fcgrasp
