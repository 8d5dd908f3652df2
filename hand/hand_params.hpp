#pragma once
/// The abstract hand filters (HandParams, issue 4) implied by a real hand (issue 27).
#include "grasp/planner.hpp"
#include "hand/hand.hpp"

namespace fcgrasp::hand {

/// Fills HandParams' distances that are 0 (off) from the hand, so that cheap filters drop, before
/// any inverse kinematics, grasps no configuration can make:
/// - max_span: the largest distance between two tip centres over the joint ranges, plus twice
///   the tip radius (a contact lies r from its tip's centre), so two contacts farther apart can
///   never be touched at once;
/// - min_contact_separation: the least distance between two tip centres, less twice the tip
///   radius, when positive: two contacts closer than that cannot both be touched.
/// Both come from 4096 configurations drawn uniformly within the limits (deterministic), so the
/// span is a slight underestimate of the true maximum: a margin of 5% is added, and 5% is taken
/// off the separation.
void derive_hand_params(const HandModel& model, HandParams& hand);

/// Gives `plan` the hand: its predicate (a HandSolver on `obstacles`), the document's hand entry,
/// and the distances of derive_hand_params.
void attach_hand(PlanParams& plan, std::shared_ptr<const HandModel> model,
                 std::shared_ptr<const Obstacles> obstacles, const SolverParams& params = {});

/// The least and the largest distance between two tip centres over the sampled configurations.
std::pair<double, double> tip_distance_range(const HandModel& model);

}  // namespace fcgrasp::hand
