#pragma once
/// The `fcgrasp.grasps/1` file: writing a plan's result and reading grasps back for `verify`.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grasp/planner.hpp"

namespace fcgrasp {

/// The document for a finished plan: parameters, stats and the ranked grasps (metres). With
/// `point_flags` (the PointFlag bits plan_grasps was given) marking any point kPointInferred,
/// each grasp also says which contacts were observed (`observed`, per contact) and how many were
/// inferred (`num_inferred`).
nlohmann::json grasps_document(const SurfacePoints& points, const PlanParams& params,
                               const PlanResult& result,
                               const std::vector<std::uint8_t>& point_flags = {});

/// Writes `doc` (indented by 1, with a final newline) to `path` with write_file_atomically(), so
/// no half-written file is left. Throws InputError(path, ...) if it cannot be written.
void write_json_atomically(const std::string& path, const nlohmann::json& doc);

/// Reads a JSON file; throws InputError(path, ...) if it is missing or not JSON.
nlohmann::json read_json(const std::string& path);

}  // namespace fcgrasp
