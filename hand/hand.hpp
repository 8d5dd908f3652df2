#pragma once
/// A real hand from its URDF (issue 27): the kinematic tree (urdfdom), forward kinematics of every
/// link, the collision geometry (boxes and spheres of the URDF's <collision> elements), and the
/// solver that finds, for four contacts, a finger assignment, a palm pose and joint angles that put
/// the four fingertip spheres on the contacts from outside, within the joint limits, free of
/// collision with the object and the table, with a collision-free pre-grasp.
///
/// grasp/ does not depend on this room: HandSolver::check() is a grasp::HandCheck predicate.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grasp/hand_check.hpp"

namespace fcgrasp::hand {

/// A collision primitive of a link, in the link's frame.
struct CollisionShape {
    enum Kind { kBox, kSphere } kind = kBox;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box: full edge lengths
    double radius = 0.0;                             ///< sphere
};

struct Link {
    std::string name;
    int parent_joint = -1;  ///< index into HandModel::joints(), -1 for the root link
    std::vector<CollisionShape> collision;
    std::string mesh;  ///< the visual mesh's resolved file path ("" when none)
    Eigen::Isometry3d visual_origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

/// Every joint of the tree (fixed ones too), parents before children.
struct Joint {
    std::string name;
    enum Kind { kFixed, kRevolute } kind = kFixed;
    int parent_link = -1, child_link = -1;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  ///< parent link → joint frame
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
    int variable = -1;  ///< index into the joint vector q (revolute joints, URDF order), else -1
    double lower = 0.0, upper = 0.0;
};

struct HandSpec {
    std::string urdf;                 ///< path of the URDF file
    std::array<std::string, 4> tips;  ///< four fingertip link names
    /// The tips' sphere radius; <= 0: each tip link's collision sphere (an InputError if none).
    double tip_radius = 0.0;
    /// Where `package://NAME/...` mesh paths resolve: tried in order, as DIR/... then DIR/NAME/...
    /// with the package's first path component stripped; empty: the URDF's folder.
    std::vector<std::string> package_dirs;
    std::string name;  ///< the document's hand name; empty: the URDF's robot name
};

/// The parsed hand. Immutable after load; safe to share between threads.
class HandModel {
  public:
    /// Throws InputError naming the URDF (unreadable, not a URDF, a tip link missing, a tip
    /// without a collision sphere and no tip_radius given, fewer than 4 distinct tips, a
    /// revolute joint without limits, a tip not below the root through revolute joints).
    static HandModel load(const HandSpec& spec);

    const std::string& name() const { return name_; }
    const std::string& urdf() const { return urdf_; }
    const std::vector<Link>& links() const { return links_; }
    const std::vector<Joint>& joints() const { return joints_; }
    /// The revolute joints' names in URDF order: the order of q.
    const std::vector<std::string>& joint_names() const { return joint_names_; }
    int dof() const { return static_cast<int>(joint_names_.size()); }
    const Eigen::VectorXd& lower() const { return lower_; }
    const Eigen::VectorXd& upper() const { return upper_; }
    const std::array<std::string, 4>& tips() const { return tips_; }
    const std::array<int, 4>& tip_links() const { return tip_links_; }
    double tip_radius() const { return tip_radius_; }
    /// The largest distance between two tip centres over the joint ranges (sampled), metres:
    /// what HandParams' span can use.
    double max_tip_distance() const { return max_tip_distance_; }
    HandInfo info() const;

    /// Each link's pose in the world for the root pose `root` and joints q (size dof()).
    std::vector<Eigen::Isometry3d> link_poses(const Eigen::Isometry3d& root,
                                              const Eigen::VectorXd& q) const;
    /// The centre of tip t's sphere (the tip link's origin plus its sphere's offset).
    Eigen::Vector3d tip_centre(int t, const Eigen::Isometry3d& root,
                               const Eigen::VectorXd& q) const;
    /// Tip t's sphere centre in its tip link's frame (added: the solver's fast kinematics).
    const Eigen::Vector3d& tip_offset(int t) const { return tip_offsets_[t]; }

  private:
    std::string name_, urdf_;
    std::vector<Link> links_;
    std::vector<Joint> joints_;
    std::vector<std::string> joint_names_;
    Eigen::VectorXd lower_, upper_;
    std::array<std::string, 4> tips_;
    std::array<int, 4> tip_links_{};
    std::array<Eigen::Vector3d, 4> tip_offsets_;  // sphere centre in the tip link's frame
    double tip_radius_ = 0.0;
    double max_tip_distance_ = 0.0;
};

class Obstacles;
namespace detail {
/// Not API (the solver's penalty terms; obstacles.cpp): appends to `out` the obstacle points and
/// the triangles' surface samples (their vertices, plus interior points of long triangles, at most
/// 2.5 mm apart) that lie in the axis-aligned box [lo, hi].
void obstacle_samples(const Obstacles& o, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                      std::vector<Eigen::Vector3d>& out);
/// Not API: the table plane into `plane`; false when there is none.
bool obstacle_table(const Obstacles& o, Eigen::Vector4d& plane);
}  // namespace detail

/// What the hand must not penetrate: points (seen, completed, dense scene), triangles (a mesh
/// input), and a table plane. Built once per run; read-only and thread-safe afterwards.
class Obstacles {
  public:
    void add_points(const std::vector<Eigen::Vector3d>& points);
    void add_triangles(const std::vector<Eigen::Vector3d>& vertices,
                       const std::vector<std::array<std::uint32_t, 3>>& triangles);
    /// The table: a·x + b·y + c·z + d = 0 with (a, b, c) a unit normal pointing to the free side.
    void set_table(const Eigen::Vector4d& plane);
    /// Call once after adding: builds the spatial grid.
    void finish();

    /// Signed clearance of an oriented box (centre pose, full edge lengths): the least distance
    /// from the box to any obstacle, negative when an obstacle is inside (by how deep). Only
    /// values below `limit` need be exact: larger ones may be returned as `limit`.
    double box_clearance(const Eigen::Isometry3d& pose, const Eigen::Vector3d& size,
                         double limit) const;
    /// Signed clearance of a sphere: least distance from its surface to an obstacle, negative
    /// when an obstacle is inside it. Same `limit` convention.
    double sphere_clearance(const Eigen::Vector3d& centre, double radius, double limit) const;

  private:
    friend void detail::obstacle_samples(const Obstacles&, const Eigen::Vector3d&,
                                         const Eigen::Vector3d&, std::vector<Eigen::Vector3d>&);
    friend bool detail::obstacle_table(const Obstacles&, Eigen::Vector4d&);
    struct Impl;
    std::shared_ptr<const Impl> impl_;
    std::shared_ptr<Impl> building_;
};

struct SolverParams {
    double tip_tolerance = 1e-3;      ///< tip centre to p − r·n, metres (issue 27: 1 mm)
    double penetration = 1e-3;        ///< an obstacle deeper than this in a shape is a collision
    double pregrasp_distance = 0.02;  ///< every tip this far back along −n for the pre-grasp
    int max_assignments = 6;          ///< finger assignments tried, best initial fit first
    int starts_per_assignment = 3;    ///< initial palm poses/finger postures per assignment
    int max_iterations = 60;          ///< Levenberg–Marquardt iterations per start
    std::uint64_t seed = 0;           ///< the starts' perturbations (deterministic per grasp)
};

namespace detail {
struct SolverData;
}

/// Finds hand configurations. Thread-safe (const); deterministic for a seed.
class HandSolver {
  public:
    HandSolver(std::shared_ptr<const HandModel> model, std::shared_ptr<const Obstacles> obstacles,
               SolverParams params = {});
    /// The placement for contacts p (positions) with inward unit normals n.
    HandPlacement solve(const std::array<Eigen::Vector3d, 4>& p,
                        const std::array<Eigen::Vector3d, 4>& n) const;
    /// solve() as the planner's predicate (keeps the model and obstacles alive).
    HandCheck check() const;
    const HandModel& model() const { return *model_; }

  private:
    std::shared_ptr<const HandModel> model_;
    std::shared_ptr<const Obstacles> obstacles_;
    SolverParams params_;
    // added: the tips' joint chains, reference postures, collision shapes (built once)
    std::shared_ptr<const detail::SolverData> data_;
};

/// Re-checks a written placement (what `fcgrasp verify` runs): forward kinematics against the
/// contacts, the limits, collisions. An empty string when it holds, else what fails.
std::string recheck(const HandModel& model, const Obstacles& obstacles,
                    const std::array<Eigen::Vector3d, 4>& p,
                    const std::array<Eigen::Vector3d, 4>& n, const HandPlacement& placement,
                    const SolverParams& params = {});

/// The shipped hands: "allegro_right" → the installed (or source-tree) data folder's URDF with
/// its tips; empty optional for an unknown name.
std::optional<HandSpec> shipped_hand(const std::string& name);
std::vector<std::string> shipped_hand_names();

}  // namespace fcgrasp::hand
