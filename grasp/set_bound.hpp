#pragma once
/// A proven upper bound of the score of every grasp that a set of contacts can yield (issue 26):
/// what lets the streaming search skip a cell, a sub-cell or a sample point whose grasps could
/// never be written, and so keep the top N exact while it never enumerates them.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grasp/force_closure.hpp"

namespace fcgrasp {

/// The bound (Section IV's ε, the ranking's score ε × inferred_weight^inferred).
///
/// Why it holds: the Ferrari–Canny ε of 4 contacts is the radius of the largest ball about the
/// origin in the hull of their cones' unit-force wrenches, so for every unit direction u,
/// ε <= max over those wrenches of u·w = max over the 4 contacts of h_i(u), h_i the support of
/// contact i's cone. The inscribed linearized cones of ε lie inside the circular cones, whose
/// support has a closed form (detail::circular_contact_support). For any 4 contacts of a set S,
/// max over the 4 of h_i(u) <= max over S of h_i(u): so
///     ε(any 4 of S) <= min over u in D of max over i in S of h_i(u)
/// for any fixed set D of directions. Contacts a hand filter always removes (facing the sensor,
/// a doubtful orientation, an edge, unreachable when reachability is required) are left out of S:
/// a grasp with one is never written. The weight is at most inferred_weight^(4 - observed), with
/// `observed` the observed contacts left in S (at most 4); fewer than min_observed_contacts
/// observed, or fewer than 4 contacts, give 0 (no grasp of S can be written).
///
/// D is fixed (kDirections unit directions of wrench space): pure torques and pure forces along
/// the 26 directions of a cube's faces, edges and corners, and the 36 sums of a force axis and a
/// torque axis. Each point's 88 supports are computed once, so a set's bound costs 88 maxima a
/// member. Pure torques are what bound the grasps of a ring of contacts about an axis (a
/// concave waist, a handle): their forces point at the axis and resist a torque about it only
/// through friction, sin θ times their distance from the frame's centre.
class SetBound {
  public:
    static constexpr int kDirections = 88;

    /// Per point: whether a writable grasp may use it (`usable`) and whether it was observed.
    /// Empty vectors: every point usable and observed. `frame` and `half_angle_deg` as the
    /// ranking's ε.
    SetBound(const SurfacePoints& points, const WrenchFrame& frame, double half_angle_deg,
             std::vector<std::uint8_t> usable, std::vector<std::uint8_t> observed,
             double inferred_weight, int min_observed_contacts);

    /// The bound of the score of every writable grasp of the given points (indices into the
    /// constructor's points): 0 when no grasp of them can be written.
    /// With `centre` (a point the members' lines of force pass near: the sample point, or the
    /// cell's centre), 26 more directions, computed for it: torques about axes through the
    /// centre, u = (-t × a_p, t) with a_p = (centre - c) / L. Forces along lines through the
    /// centre have no wrench along them, so only friction (sin θ times the arm from the centre)
    /// and the lines' offsets count: what bounds the many grasps of a point where many axes meet.
    double operator()(const std::uint32_t* members, std::size_t count,
                      const Eigen::Vector3d* centre = nullptr) const;
    double operator()(const std::vector<std::uint32_t>& members,
                      const Eigen::Vector3d* centre = nullptr) const {
        return (*this)(members.data(), members.size(), centre);
    }

  private:
    std::vector<std::uint8_t> usable_, observed_;
    double inferred_weight_;
    int min_observed_;
    WrenchFrame frame_;
    std::vector<double> support_;       // per point, kDirections supports
    std::vector<double> arms_, units_;  // per point, (x - c) / L and the unit normal
    double cos_theta_ = 1.0, sin_theta_ = 0.0;
};

}  // namespace fcgrasp
