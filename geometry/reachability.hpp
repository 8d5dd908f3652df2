#pragma once
/// Finger reachability (issue 4, `grasp.require_reachable`): can a finger approach a contact along
/// its outward normal without meeting the object or the table first?
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "geometry/cloud.hpp"

namespace fcgrasp {

struct ReachabilityParams {
    double finger_length = 0.1;  ///< length of the approach ray, metres, > 0
    /// Radius of the sphere around each obstacle point, metres; 0 = three times the median
    /// distance from an obstacle point to its nearest neighbour, so that the spheres close the
    /// gaps of a random sampling (a finger ray does not slip between them).
    double obstacle_radius = 0.0;
    void validate() const;  ///< throws InputError("grasp.finger_length", ...) and the like
};

struct ReachabilityReport {
    std::size_t unreachable_by_object = 0, unreachable_by_plane = 0;
    double obstacle_radius = 0.0;  ///< the radius used, metres
};

/// For each contact (position, unit inward normal): 1 if a finger can approach it, else 0.
///
/// A ray leaves the contact along the outward normal. It is cast with Embree against the
/// obstacle points as spheres (the object's points before downsampling, so thin gaps between
/// downsampled points do not let it through), starting 3 sphere radii out so that the contact's
/// own neighbourhood is not hit, and against the support plane (the removed table, as an infinite
/// plane: the object stands on it), from the contact itself. A hit within finger_length means the
/// finger cannot approach. The finger is modelled as a ray: its width is not considered.
/// Throws InputError for mismatched sizes or non-finite values.
std::vector<std::uint8_t> contact_reachability(const std::vector<Eigen::Vector3d>& contacts,
                                               const std::vector<Eigen::Vector3d>& inward_normals,
                                               const std::vector<Eigen::Vector3f>& obstacle_points,
                                               const std::optional<Plane>& support_plane,
                                               const ReachabilityParams& params,
                                               ReachabilityReport* report = nullptr);

}  // namespace fcgrasp
