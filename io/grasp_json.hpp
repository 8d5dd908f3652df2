#pragma once
/// The `fcgrasp.grasps/1` file: writing a plan's result and reading grasps back for `verify`.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"

namespace fcgrasp {

/// The document for a finished plan: parameters, stats and the ranked grasps (metres). With
/// `point_flags` (the PointFlag bits plan_grasps was given) marking any point kPointInferred,
/// each grasp also says which contacts were observed (`observed`, per contact) and how many were
/// inferred (`num_inferred`). Without `include_grasps`, `grasps` is left empty (the summary:
/// parameters, stats, torque reference and reason, cheap whatever the number of grasps).
nlohmann::json grasps_document(const SurfacePoints& points, const PlanParams& params,
                               const PlanResult& result,
                               const std::vector<std::uint8_t>& point_flags = {},
                               bool include_grasps = true);

/// Writes `doc` (indented by 1, with a final newline) to `path` with write_file_atomically(), so
/// no half-written file is left. Throws InputError(path, ...) if it cannot be written.
void write_json_atomically(const std::string& path, const nlohmann::json& doc);

/// What verify_grasps_document found: the cone model it used and, per grasp, whether it passed.
struct VerifyOutcome {
    ForceClosureParams params;  ///< half angle from the document, cone edges as resolved
    std::vector<bool> passed;   ///< one per grasp, in the document's order
};

/// Re-checks every grasp of a `fcgrasp.grasps/1` document with the exact test (`fcgrasp
/// verify`): the cone model is the document's `parameters.cone_edges` (16 when absent) unless
/// `cone_edges_override` > 0, the half angle its `parameters.half_angle_deg` (or `mu`), the
/// torques about its `torque_reference`. Throws InputError(subject, ...) for a document that is
/// not such a file or a grasp without 4 finite positions and normals, and
/// InputError("--cone-edges", ...) for fewer than 16 edges.
VerifyOutcome verify_grasps_document(const nlohmann::json& doc, const std::string& subject,
                                     int cone_edges_override = 0);

/// Reads a JSON file; throws InputError(path, ...) if it is missing or not JSON.
nlohmann::json read_json(const std::string& path);

}  // namespace fcgrasp
