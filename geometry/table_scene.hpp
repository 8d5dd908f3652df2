#pragma once
/// Objects standing on a table, seen by one camera: the ground truth of single-view completion
/// (issue 10). Meshes made here (a box, an upright cylinder, a bowl) and meshes from files are
/// stood on the plane z = 0 with a table under them, cameras are placed around them at a height,
/// and a point is matched to its nearest place on the mesh (the grasps that must hold there).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "geometry/triangle_mesh.hpp"

namespace fcgrasp {

/// T_world_camera of a camera at `eye` looking at `target` (camera x right, y down, z forward).
/// The world up is +z, or +y when the view is within about 8° of vertical.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

/// A closed box of `size` (metres) standing on z = 0, centred over the origin, turned by `yaw`
/// (radians) about z; faces wound outward.
TriangleMesh box_mesh(const Eigen::Vector3d& size, double yaw = 0.0);
/// A closed cylinder of `radius` and `height` standing on z = 0 about the z axis, `sides` >= 3.
TriangleMesh cylinder_mesh(double radius, double height, int sides = 48);
/// A bowl standing on z = 0 about the z axis: a closed surface of revolution whose outer wall
/// rises as a quarter ellipse from a flat foot of 0.45·radius to the rim (`radius`, `height`),
/// with an inner wall `wall` thick and a rounded-off flat rim; `sides` >= 3.
TriangleMesh bowl_mesh(double radius, double height, double wall, int sides = 48);

/// An object stood on a table: moved so that its lowest point lies on z = 0 with the centre of
/// its bounding box over the origin (its own +z is up), and the table, a square of
/// 2·table_half_size (metres) on z = 0 under it.
struct TableScene {
    TriangleMesh object;      ///< the moved object, world frame (metres)
    TriangleMesh with_table;  ///< object and table, for rendering
    Eigen::Vector3d offset;   ///< world = object's frame + offset
    double height = 0.0;      ///< the object's height above the table
};
TableScene stand_on_table(const TriangleMesh& object, double table_half_size = 0.6);

/// `views` cameras around the z axis, at horizontal distance `distance` and `height` above the
/// table, the first at azimuth `azimuth0_rad` (from +x towards +y) and the others evenly spread,
/// each looking at (0, 0, target_height): T_world_camera of each.
std::vector<Eigen::Isometry3d> table_cameras(int views, double distance, double height,
                                             double target_height, double azimuth0_rad = 0.0);

/// The closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// The nearest place of a mesh to a point, and the mesh's inward face normal there.
struct MeshPoint {
    Eigen::Vector3d position;
    Eigen::Vector3d inward_normal;  ///< -(face normal) of an outward-wound face, unit
    double distance = 0.0;
};
/// Brute force over the faces (ground truth for tests and benchmarks, a few thousand queries
/// at most); `mesh` must be wound outward (orient_faces_outward). Zero-area faces are skipped.
MeshPoint nearest_on_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& p);

}  // namespace fcgrasp
