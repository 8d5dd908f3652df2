#include "geometry/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/knn_tree.hpp"
#include "geometry/raycast_scene.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
void ReachabilityParams::validate() const {
    if (!(finger_length > 0.0) || !std::isfinite(finger_length))
        throw InputError("grasp.finger_length",
                         "= " + std::to_string(finger_length) + " must be a length > 0 (metres)");
    if (!(obstacle_radius >= 0.0) || !std::isfinite(obstacle_radius))
        throw InputError("obstacle_radius",
                         "= " + std::to_string(obstacle_radius) + " must be >= 0 (metres)");
}

std::vector<std::uint8_t> contact_reachability(const std::vector<Eigen::Vector3d>& contacts,
                                               const std::vector<Eigen::Vector3d>& inward_normals,
                                               const std::vector<Eigen::Vector3f>& obstacle_points,
                                               const std::optional<Plane>& support_plane,
                                               const ReachabilityParams& params,
                                               ReachabilityReport* report) {
    params.validate();
    if (contacts.size() != inward_normals.size())
        throw InputError("reachability", std::to_string(contacts.size()) + " contacts and " +
                                             std::to_string(inward_normals.size()) +
                                             " normals; the sizes must be equal");
    ReachabilityReport local;
    ReachabilityReport& rep = report ? *report : local;
    std::vector<std::uint8_t> ok(contacts.size(), 1);
    if (contacts.empty()) return ok;

    // The support plane: oriented so that the object (the contacts' centroid) is on its + side.
    if (support_plane) {
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (const auto& c : contacts) centroid += c;
        centroid /= static_cast<double>(contacts.size());
        const double side =
            support_plane->normal.dot(centroid) + support_plane->offset >= 0.0 ? 1.0 : -1.0;
        const Eigen::Vector3d up = side * support_plane->normal;
        const double offset = side * support_plane->offset;
        for (std::size_t i = 0; i < contacts.size(); ++i) {
            const double height = up.dot(contacts[i]) + offset;
            const Eigen::Vector3d outward = -inward_normals[i].normalized();
            const double descent = -up.dot(outward);  // > 0: the finger ray goes down
            const bool blocked =
                height <= 0.0 || (descent > 0.0 && height / descent <= params.finger_length);
            if (blocked) {
                ok[i] = 0;
                ++rep.unreachable_by_plane;
            }
        }
    }

    if (obstacle_points.empty()) return ok;
    // Three nearest-neighbour distances: for points spread at random with density ρ per m² the
    // median neighbour distance is about 0.47/√ρ, so spheres of 1.4/√ρ leave e^(−πρr²) ≈ 0.2% of
    // the surface uncovered, and a finger ray does not slip between them.
    rep.obstacle_radius = params.obstacle_radius > 0.0
                              ? params.obstacle_radius
                              : 3.0 * median_spacing(obstacle_points, 2000);
    if (!(rep.obstacle_radius > 0.0)) return ok;  // a single obstacle point: nothing to hit
    RaycastScene scene;
    scene.add_spheres(obstacle_points, rep.obstacle_radius);
    scene.commit();
    std::vector<Ray> rays(contacts.size());
    const double start = 3.0 * rep.obstacle_radius;
    for (std::size_t i = 0; i < contacts.size(); ++i) {
        const double n = inward_normals[i].norm();
        if (!(n > 0.0) || !std::isfinite(n))
            throw InputError("reachability",
                             "normal " + std::to_string(i) + " is zero or not finite");
        rays[i].origin = contacts[i];
        rays[i].direction = -inward_normals[i] / n;
        rays[i].t_near = start;
        rays[i].t_far = std::max(start, params.finger_length);
    }
    const std::vector<RayHit> hits = scene.cast_many(rays);
    for (std::size_t i = 0; i < contacts.size(); ++i) {
        if (hits[i].hit() && start < params.finger_length) {
            if (ok[i]) ++rep.unreachable_by_object;
            ok[i] = 0;
        }
    }
    return ok;
}

}  // namespace fcgrasp
