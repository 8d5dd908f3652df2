#pragma once
/// A real hand's feasibility as the planner sees it (issue 27): a predicate on the four contacts,
/// given by the caller (hand/ builds one from a URDF). grasp/ stays free of URDF and kinematics:
/// the ranking asks the predicate lazily, only for grasps at the top of its exact order (those it
/// would write, and the seeds of refinement), never for the millions the search finds.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fcgrasp {

/// One hand configuration for one grasp, or why there is none. All lengths in metres, in the
/// points' frame.
struct HandPlacement {
    /// The first check that failed, in the order stats.hand counts them.
    enum Cause : std::uint8_t {
        kFeasible = 0,
        kReach = 1,        ///< no palm pose and joints put the four tips on the contacts (1 mm)
        kJointLimits = 2,  ///< tips reached only with a joint outside its URDF limits
        kCollision = 3,    ///< the grasping configuration collides with the object or table
        kPregrasp = 4,     ///< no collision-free pre-grasp, every tip 2 cm back on its approach
    };
    static constexpr int kCauses = 5;
    Cause cause = kReach;
    bool feasible() const { return cause == kFeasible; }
    /// Per contact, the index of the tip (into the hand's `tips`) that takes it.
    std::array<int, 4> fingers{{0, 1, 2, 3}};
    /// The URDF root link's pose: [tx, ty, tz, qx, qy, qz, qw].
    std::array<double, 7> palm_pose{{0, 0, 0, 0, 0, 0, 1}};
    std::vector<double> joints;           ///< the hand's revolute joints, in joint_names order
    std::vector<double> pregrasp_joints;  ///< the same palm pose, every tip 2 cm back
    double tip_error = 0.0;               ///< max over tips of |tip centre − (p − r·n)|
    double clearance = 0.0;  ///< least distance from any link (not the tips) to the obstacles
};

/// The predicate: contacts (positions, inward unit normals) to a placement. Must be thread-safe
/// and deterministic (the same contacts give the same placement on every thread count).
using HandCheck = std::function<HandPlacement(const std::array<Eigen::Vector3d, 4>& positions,
                                              const std::array<Eigen::Vector3d, 4>& normals)>;

/// What a run says of its hand: the document's `hand` entry.
struct HandInfo {
    std::string name;  ///< e.g. "allegro_right"
    std::string urdf;  ///< the URDF's path
    std::vector<std::string> joint_names;
    std::array<std::string, 4> tips;  ///< tip link names
    double tip_radius = 0.0;
};

}  // namespace fcgrasp
