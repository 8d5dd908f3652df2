#pragma once
/// Synthetic depth images of a triangle mesh by ray casting (RaycastScene), without OpenCV.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "geometry/triangle_mesh.hpp"

namespace fcgrasp {

/// Pinhole intrinsics in pixels. Pixel (u, v) (column u, row v, integers) has its centre ray along
/// ((u − cx)/fx, (v − cy)/fy, 1) in the camera frame (x right, y down, looking along +z).
struct CameraIntrinsics {
    double fx = 525.0;           ///< focal length along x, pixels, > 0
    double fy = 525.0;           ///< focal length along y, pixels, > 0
    double cx = 319.5;           ///< principal point column, pixels
    double cy = 239.5;           ///< principal point row, pixels
    std::uint32_t width = 640;   ///< columns, >= 1
    std::uint32_t height = 480;  ///< rows, >= 1
    /// Throws InputError("render_depth", ...) naming the field.
    void validate() const;
};

/// Depth image (row-major, index v·width + u) of `mesh` (world frame, metres) seen by a camera at
/// pose `T_world_camera` (camera → world). Each pixel holds the z of the first surface along its
/// centre ray in the camera frame, metres, or 0 where the ray hits nothing. Surfaces behind the
/// camera (z <= 0) are never seen. Throws InputError for bad intrinsics or a bad mesh.
std::vector<float> render_depth(const TriangleMesh& mesh, const CameraIntrinsics& intrinsics,
                                const Eigen::Isometry3d& T_world_camera);

}  // namespace fcgrasp
