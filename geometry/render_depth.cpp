#include "geometry/render_depth.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "geometry/raycast_scene.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void CameraIntrinsics::validate() const {
    if (!(fx > 0.0) || !std::isfinite(fx)) {
        throw InputError("render_depth", "fx = " + std::to_string(fx) + " must be > 0");
    }
    if (!(fy > 0.0) || !std::isfinite(fy)) {
        throw InputError("render_depth", "fy = " + std::to_string(fy) + " must be > 0");
    }
    if (!std::isfinite(cx) || !std::isfinite(cy)) {
        throw InputError("render_depth", "cx and cy must be finite");
    }
    if (width < 1 || height < 1) {
        throw InputError("render_depth", "width = " + std::to_string(width) + " and height = " +
                                             std::to_string(height) + " must be >= 1");
    }
}

std::vector<float> render_depth(const TriangleMesh& mesh, const CameraIntrinsics& intrinsics,
                                const Eigen::Isometry3d& T_world_camera) {
    intrinsics.validate();
    RaycastScene scene;
    scene.add_triangles(mesh.vertices, mesh.faces);
    scene.commit();

    const Eigen::Matrix3d R_world_camera = T_world_camera.linear();
    const Eigen::Vector3d origin_world = T_world_camera.translation();
    const std::size_t width = intrinsics.width, height = intrinsics.height;
    std::vector<Ray> rays(width * height);
    for (std::size_t v = 0; v < height; ++v) {
        for (std::size_t u = 0; u < width; ++u) {
            // With a direction whose camera z is 1, the hit's t is its depth.
            const Eigen::Vector3d direction_camera(
                (static_cast<double>(u) - intrinsics.cx) / intrinsics.fx,
                (static_cast<double>(v) - intrinsics.cy) / intrinsics.fy, 1.0);
            Ray& ray = rays[v * width + u];
            ray.origin = origin_world;
            ray.direction = R_world_camera * direction_camera;
            ray.t_near = 0.0;
            ray.t_far = std::numeric_limits<double>::infinity();
        }
    }
    const std::vector<RayHit> hits = scene.cast_many(rays);
    std::vector<float> depth(hits.size(), 0.0f);
    for (std::size_t i = 0; i < hits.size(); ++i) {
        if (hits[i].hit()) depth[i] = static_cast<float>(hits[i].t);
    }
    return depth;
}

}  // namespace fcgrasp
