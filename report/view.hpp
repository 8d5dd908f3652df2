#pragma once
/// The view of the report picture: orthographic, looking along the smallest principal axis of the
/// points, tilted and turned, scaled so what must be seen fits the panel. The same in all panels.
#include <Eigen/Core>
#include <vector>

namespace fcgrasp {

/// An orthographic camera: world points (metres) to render pixels and depth.
struct View {
    /// Rows: image right, image up, towards the camera (world frame).
    Eigen::Matrix3d R_view_world = Eigen::Matrix3d::Identity();
    /// The world point that appears at (cx, cy), metres.
    Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
    /// Render pixels per metre.
    double scale = 1.0;
    /// Where centre_world appears, render pixels (u right, v down).
    double cx = 0.0, cy = 0.0;

    /// (u, v) render pixels and depth (metres along the viewing direction, larger = farther).
    Eigen::Vector3d project(const Eigen::Vector3d& p_world) const {
        const Eigen::Vector3d q = R_view_world * (p_world - centre_world);
        return {cx + scale * q.x(), cy - scale * q.y(), -q.z()};
    }
};

/// The rotation of the view of `points` (world, metres; at least one): before tilt and turn, the
/// largest principal axis is image right, the middle one image up and the smallest one points
/// towards the camera, each eigenvector sign-fixed so its largest component is positive (the same
/// points give the same view). The camera is then tilted by `tilt_deg` towards image up and
/// turned by `turn_deg` about the new up. Returns R_view_world (rows: right, up, towards).
Eigen::Matrix3d view_rotation(const std::vector<Eigen::Vector3d>& points, double tilt_deg,
                              double turn_deg);

/// The panel a view is fitted into.
struct ViewFrame {
    /// Final panel size, pixels.
    int width_px = 0, height_px = 0;
    /// Final pixels left free above the drawing (the caption) and at the other edges.
    double top_px = 0.0, margin_px = 0.0;
    /// Render pixels per final pixel.
    int supersample = 1;
};

/// The view with rotation `R_view_world` that shows all of `fit` (world, metres; at least one)
/// as large as `frame` allows, centred in the free area; `depth_centre_world` fixes the depth
/// origin (where depth 0 is). Degenerate extents are treated as 1e-9 m.
View fit_view(const Eigen::Matrix3d& R_view_world, const std::vector<Eigen::Vector3d>& fit,
              const Eigen::Vector3d& depth_centre_world, const ViewFrame& frame);

/// The median distance from a point to its nearest other point, metres, over up to about 400
/// evenly strided points (brute force: O(400 n)). A point whose nearest neighbour coincides with
/// it is left out; 0 when every point is.
double median_spacing(const std::vector<Eigen::Vector3d>& points);

}  // namespace fcgrasp
