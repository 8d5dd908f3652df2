#pragma once
/// Depth images to organised point clouds (pinhole back-projection), their intrinsics, and the
/// fusion of several posed frames.
#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "geometry/cloud.hpp"

namespace fcgrasp {

/// Reads intrinsics, as JSON when the extension is `.json`, otherwise as YAML. Accepted keys, the
/// first present wins:
///  - `fx`, `fy`, `cx`, `cy` (numbers);
///  - `K` or `k` (ROS CameraInfo), `cam_K` (LineMOD/BOP camera.json) or `camera_matrix: {data}`
///    (ROS camera_calibration YAML): 9 numbers, row-major [fx 0 cx; 0 fy cy; 0 0 1];
///  - `intrinsic_matrix` (Open3D PinholeCameraIntrinsic JSON): 9 numbers, column-major.
/// Throws InputError(path, ...) for a missing or unparsable file, no accepted key, a matrix that
/// is not 9 numbers of the form above (non-zero skew, last row not 0 0 1), or invalid values.
Intrinsics read_intrinsics(const std::string& path);

/// A detector's object mask: an 8- or 16-bit one-channel PNG or TIFF, each distinct non-zero
/// value one object (Contact-GraspNet's segmentation map). Throws InputError(path, ...) for a
/// missing or undecodable file, or one of another pixel type (naming it).
LabelImage read_label_image(const std::string& path);

/// Writes `labels` as a 16-bit one-channel PNG (0 = no object). Throws InputError(path, ...)
/// when it cannot be written.
void write_label_png(const std::string& path, const LabelImage& labels);

/// An intrinsics file with the depth scale it may carry.
struct IntrinsicsFile {
    Intrinsics intrinsics;
    /// Metres per depth unit, when the file says: a BOP/LineMOD camera.json's `depth_scale`
    /// (millimetres per unit, so 1.0 gives 0.001) or a PCL grabber XML's z_multiplication_factor.
    std::optional<double> depth_scale_m;
};

/// read_intrinsics, also accepting PCL's OpenNI grabber XML (`.xml`: <depth> with
/// focal_length_x/y and principal_point_x/y), and the depth scale where the file has one.
IntrinsicsFile read_intrinsics_file(const std::string& path);

/// A depth range along the optical axis applied during back-projection (the depth_range stage
/// done at the pixel), with what it dropped.
struct DepthCut {
    double min_m = 0.0, max_m = std::numeric_limits<double>::infinity();
    std::size_t near = 0, far = 0;  ///< pixels with a reading nearer than min / farther than max
};

/// Back-projects a depth image: z = d·depth_scale, x = (u − cx)·z/fx, y = (v − cy)·z/fy in the
/// camera frame (x right, y down, z forward, metres), then world = T_world_camera·p. The image is
/// read with OpenCV (PNG, TIFF, ...): 16-bit unsigned single-channel (d in units of depth_scale
/// metres) or 32-bit float single-channel (d in metres; depth_scale ignored). Pixels with d = 0 (or
/// a non-finite or negative float), pixels whose mask value is 0 and, with `cut`, pixels whose z
/// is outside [cut.min_m, cut.max_m] give no point (the cloud holds the valid pixels in row-major
/// order; `holes` counts the invalid and masked ones, `cut` the ones outside the range). The mask
/// is an 8-bit single-channel image of the same size, nonzero = keep. The cloud has one sensor:
/// the camera, with its pose, axis and intrinsics. `image`, when given, receives the z image
/// (metres, 0 where there is no reading). Rows are back-projected in parallel.
/// Throws InputError(path or mask path, ...) for a missing file, an undecodable image, a wrong
/// type ("16-bit or 32-bit float single-channel image expected, got 8-bit 3-channel") or a mask
/// of another size or type; InputError("intrinsics.fx", ...) etc. for bad intrinsics and
/// InputError("depth_scale", ...) unless depth_scale is finite and > 0.
Cloud depth_to_cloud(const std::string& path, const Intrinsics& intrinsics,
                     double depth_scale = 0.001,
                     const std::optional<std::string>& mask_path = std::nullopt,
                     const std::optional<Eigen::Isometry3d>& T_world_camera = std::nullopt,
                     DepthCut* cut = nullptr, DepthImage* image = nullptr,
                     std::size_t* holes = nullptr);

/// One posed depth frame for fuse_depth_frames.
struct DepthFrame {
    std::string depth_path;
    std::optional<std::string> mask_path;
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< metres
};

/// depth_to_cloud for every frame (shared intrinsics and scale), concatenated: one sensor per
/// frame. `images`, when given, receives each frame's z image (sensor = frame index); `cut` and
/// `holes` add up over the frames.
Cloud fuse_depth_frames(const std::vector<DepthFrame>& frames, const Intrinsics& intrinsics,
                        double depth_scale = 0.001, DepthCut* cut = nullptr,
                        std::vector<DepthImage>* images = nullptr, std::size_t* holes = nullptr);

}  // namespace fcgrasp
