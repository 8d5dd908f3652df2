#pragma once
/// Range scans from files (PCD, PLY point sets; read by io/scan_file.hpp) into the world frame, as
/// Clouds, and their fusion. read_scan_header (io/scan_file.hpp) reads only a scan's header.
#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "geometry/cloud.hpp"
#include "io/scan_file.hpp"

namespace fcgrasp {

struct ScanParams {
    /// File units to metres (0.001 for a scan in millimetres); finite and > 0. Applied to the
    /// coordinates and the PCD VIEWPOINT translation, before the pose.
    double scale = 1.0;
    /// Pose of the scan's frame in the world (world = T·(scale·p), metres). Identity when unset.
    /// A given pose is also taken as the sensor's pose (see load_scan for the sensor origins).
    std::optional<Eigen::Isometry3d> T_world_scan;
    /// The sensor's position in the scan's frame (file units), overriding the file's VIEWPOINT:
    /// a sensor whose position is known.
    std::optional<Eigen::Vector3d> viewpoint;
    /// Throws InputError("scale", ...) unless scale is finite and > 0, and
    /// InputError("T_world_scan", ...) unless the pose is finite.
    void validate() const;
};

/// A scan loaded by load_scan, with what the loader saw.
struct Scan {
    Cloud cloud;  ///< world frame, metres
    /// The PCD's VIEWPOINT differs from PCL's default (0 0 0 1 0 0 0); always false for PLY.
    bool had_viewpoint = false;
    /// Points of an unorganised file with a non-finite coordinate or normal, dropped.
    std::size_t dropped_non_finite = 0;
    /// Points of an organised file with a non-finite coordinate or normal, dropped.
    std::size_t holes = 0;
    /// The file's WIDTH and HEIGHT (HEIGHT > 1: an organised scan, e.g. one camera frame).
    std::uint32_t width = 0, height = 1;
    /// Per point of an organised file, its pixel (row-major index into width x height).
    std::vector<std::uint32_t> pixels;
};

/// The pinhole camera of an organised scan seen by one sensor, fitted to its grid: u = fx·x/z +
/// cx and v = fy·y/z + cy in the sensor frame, least squares over the valid points. Accepted only
/// when the RMS residual is below `max_rms_px` in both axes (a real camera frame such as a Kinect
/// PCD fits to 1e-4 px; a grid of anything else does not): then the sensor gets the intrinsics,
/// its optical axis and the image size, and `image` (when given) the depth per pixel. Returns
/// whether it was accepted. Needs scan.pixels and exactly one sensor.
bool fit_organised_camera(Scan& scan, DepthImage* image, double max_rms_px = 0.5);

/// Loads a scan, chosen by extension (case-insensitive):
///  - `.pcd`: DATA ascii, binary or binary_compressed; any fields, of which x y z (float32 or
///    float64, COUNT 1) are read, and normal_x normal_y normal_z when all three are present.
///    HEIGHT > 1 is an organised file (Scan::width x height, row-major); its invalid points are
///    dropped and counted as `holes`, those of an unorganised file as `dropped_non_finite`.
///  - `.ply` (ascii, binary_little_endian, binary_big_endian): a point set, the `vertex` element's
///    x y z and, when all three are present, nx ny nz (any scalar type). Other elements without
///    faces (e.g. Cyberware `range_grid`) are skipped; the cloud is unorganised. A PLY with faces
///    is refused (load it with load_mesh, io/mesh_file.hpp).
/// A point is invalid when a coordinate or (with normals) a normal component is not finite. Normals
/// are rotated with the pose and normalised to unit length (outward/inward unknown:
/// `normals_inward` is false).
/// The sensor: one, at T·(scale·v) where v is the VIEWPOINT translation, when a pose is given or
/// the PCD has a non-default VIEWPOINT (v = 0 otherwise — so a pose alone puts the sensor at the
/// scan frame's origin); its optical axis is unknown. With neither, the cloud has no sensor.
/// The VIEWPOINT rotation is not applied to the points (as in PCL, the points are already in the
/// cloud's frame).
/// Throws InputError(path, ...) for a missing or non-regular file, an unknown extension, a
/// malformed or truncated file, missing or non-float x y z, a partial or non-float normal triple,
/// a finite normal of length < 1e-6, or a PLY with faces; InputError("scale"/"T_world_scan", ...)
/// for bad params.
Scan load_scan(const std::string& path, const ScanParams& params = {});

/// Concatenates clouds in order (Cloud::append): each input's sensors are appended to the
/// table. Normals and sensors are kept only when every non-empty input has them;
/// `normals_inward` only if every input has it set.
Cloud fuse_scans(const std::vector<Cloud>& scans);

}  // namespace fcgrasp
