#pragma once
/// The hand as report.html draws it (issue 28): each link's mesh and collision shapes, and per
/// written grasp every link's world pose from the forward kinematics of its configuration.
#include <nlohmann/json.hpp>

#include "hand/hand.hpp"

namespace fcgrasp::hand {

/// The payload's `hand` entry (viewer/README.md) for the grasps of `document` (their `hand`
/// entries' palm_pose and joints; null poses where a grasp has no configuration). STL meshes
/// are embedded (base64); a mesh that cannot be read is left out (the link is drawn by its
/// collision shapes).
nlohmann::json viewer_hand(const HandModel& model, const nlohmann::json& document);

/// The pose [tx, ty, tz, qx, qy, qz, qw] as an isometry.
Eigen::Isometry3d pose_from_array(const std::array<double, 7>& pose);

}  // namespace fcgrasp::hand
