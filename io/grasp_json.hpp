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

/// One object's search for merge_object_documents: its id, the indices of its points among all
/// the points, and its grasps_document.
struct ObjectDocument {
    std::uint32_t id = 0;
    std::vector<std::uint32_t> indices;
    nlohmann::json doc;
};

/// The `fcgrasp.grasps/2` document of several objects searched apart: the first object's
/// parameters, `objects` (per object `id`, `torque_reference`, `stats`, `grasps_written` and its
/// `reason` when it has no grasp), every object's grasps in object order with `object` and their
/// `indices` into all `num_points` points, totals in `stats` (num_points, num_grasps, num_output,
/// num_objects) and a `reason` joining the objects' when no grasp was written. `extra_reasons`
/// are objects that never reached the search (id, why).
nlohmann::json merge_object_documents(
    std::vector<ObjectDocument> objects, std::size_t num_points,
    const std::vector<std::pair<std::uint32_t, std::string>>& extra_reasons = {});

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
