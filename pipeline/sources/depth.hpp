#pragma once
/// Depth images to organised point clouds (pinhole back-projection), their intrinsics, and the
/// fusion of several posed frames.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "filters/cloud.hpp"

namespace fcgrasp {

/// Pinhole intrinsics of a depth camera, pixels. Pixel (u, v) is (column, row), the centre of the
/// top-left pixel is (0, 0); no skew, no distortion (the depth image is taken as rectified).
struct Intrinsics {
    double fx = 0.0;  ///< focal length along u, pixels, finite and > 0
    double fy = 0.0;  ///< focal length along v, pixels, finite and > 0
    double cx = 0.0;  ///< principal point column, pixels, finite
    double cy = 0.0;  ///< principal point row, pixels, finite
    /// Throws InputError("intrinsics.fx", "= 0 must be finite and > 0") and the like.
    void validate() const;
};

/// Reads intrinsics, as JSON when the extension is `.json`, otherwise as YAML. Accepted keys, the
/// first present wins:
///  - `fx`, `fy`, `cx`, `cy` (numbers);
///  - `K` or `k` (ROS CameraInfo), `cam_K` (LineMOD/BOP camera.json) or `camera_matrix: {data}`
///    (ROS camera_calibration YAML): 9 numbers, row-major [fx 0 cx; 0 fy cy; 0 0 1];
///  - `intrinsic_matrix` (Open3D PinholeCameraIntrinsic JSON): 9 numbers, column-major.
/// Throws InputError(path, ...) for a missing or unparsable file, no accepted key, a matrix that
/// is not 9 numbers of the form above (non-zero skew, last row not 0 0 1), or invalid values.
Intrinsics read_intrinsics(const std::string& path);

/// Back-projects a depth image into an organised cloud (width x height of the image, row-major):
/// z = d·depth_scale, x = (u − cx)·z/fx, y = (v − cy)·z/fy in the camera frame (x right, y down,
/// z forward, metres), then world = T_world_camera·p. The image is read with OpenCV
/// (PNG, TIFF, ...): 16-bit unsigned single-channel (d in units of depth_scale metres) or 32-bit
/// float single-channel (d in metres; depth_scale ignored). Pixels with d = 0 (or a non-finite or
/// negative float) and pixels whose mask value is 0 become NaN holes. The mask is an 8-bit
/// single-channel image of the same size, nonzero = keep. Sensor origins: the camera position
/// (T_world_camera's translation, the origin without a pose) for every point, holes included.
/// Throws InputError(path or mask path, ...) for a missing file, an undecodable image, a wrong
/// type ("16-bit or 32-bit float single-channel image expected, got 8-bit 3-channel") or a mask
/// of another size or type; InputError("intrinsics.fx", ...) etc. for bad intrinsics and
/// InputError("depth_scale", ...) unless depth_scale is finite and > 0.
Cloud depth_to_cloud(const std::string& path, const Intrinsics& intrinsics,
                     double depth_scale = 0.001,
                     const std::optional<std::string>& mask_path = std::nullopt,
                     const std::optional<Eigen::Isometry3d>& T_world_camera = std::nullopt);

/// One posed depth frame for fuse_depth_frames.
struct DepthFrame {
    std::string depth_path;
    std::optional<std::string> mask_path;
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< metres
};

/// depth_to_cloud for every frame (shared intrinsics and scale), concatenated with fuse_scans:
/// unorganised, holes dropped, each point's sensor origin its frame's camera position.
Cloud fuse_depth_frames(const std::vector<DepthFrame>& frames, const Intrinsics& intrinsics,
                        double depth_scale = 0.001);

}  // namespace fcgrasp
