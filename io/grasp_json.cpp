#include "io/grasp_json.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "io/atomic_file.hpp"

namespace fcgrasp {
namespace {

std::array<Eigen::Vector3d, 4> rows4(const nlohmann::json& a, const std::string& subject_path,
                                     const std::string& what) {
    if (!a.is_array() || a.size() != 4)
        throw InputError(subject_path, what + " must be a list of 4 [x, y, z] triples");
    std::array<Eigen::Vector3d, 4> out;
    for (int i = 0; i < 4; ++i) {
        const auto& r = a[i];
        if (!r.is_array() || r.size() != 3 || !r[0].is_number() || !r[1].is_number() ||
            !r[2].is_number())
            throw InputError(subject_path, what + "[" + std::to_string(i) + "] must be [x, y, z]");
        out[i] = Eigen::Vector3d(r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
        if (!out[i].allFinite())
            throw InputError(subject_path, what + "[" + std::to_string(i) + "] is not finite");
    }
    return out;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// "plane", "line", "point" or "" for the shape of the points' spread (principal axes).
std::string flat_shape(const SurfacePoints& points) {
    if (points.size() == 0) return "";
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points.positions) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : points.positions) cov += (p - mean) * (p - mean).transpose();
    cov /= static_cast<double>(points.size());
    const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues();
    const double largest = std::sqrt(std::max(ev[2], 0.0));
    if (!(largest > 0.0)) return "point";
    const double tol = 1e-4 * largest;
    if (std::sqrt(std::max(ev[1], 0.0)) < tol) return "line";
    if (std::sqrt(std::max(ev[0], 0.0)) < tol) return "plane";
    return "";
}

std::string describe_empty(const SurfacePoints& points, const PlanResult& r,
                           const PlanParams& params) {
    const SearchStats& s = r.stats.search;
    const PlanStats& st = r.stats;
    const std::string shape = flat_shape(points);
    if (shape == "point")
        return "all " + std::to_string(points.size()) +
               " points are at one place: there is no surface to grasp";
    if (shape == "line")
        return "all " + std::to_string(points.size()) +
               " points lie on one line: a line has no surface to put four fingers on; check the "
               "source or its units";
    if (shape == "plane")
        return "all " + std::to_string(points.size()) +
               " points lie on one plane: their normals cannot positively span 3D space, so no "
               "force-closure grasp exists; a flat scan (a table, a wall, one face of a box) "
               "needs the rest of the object: fuse more views or remove the plane";
    if (params.hand_required() && st.hand_checked > 0 && st.hand[HandPlacement::kFeasible] == 0) {
        const std::string name = params.hand_info ? params.hand_info->name : "hand";
        return "the hand " + name + " can make none of the " + std::to_string(st.hand_checked) +
               " best grasps it was given (reach " +
               std::to_string(st.hand[HandPlacement::kReach]) + ", joint limits " +
               std::to_string(st.hand[HandPlacement::kJointLimits]) + ", collision " +
               std::to_string(st.hand[HandPlacement::kCollision]) + ", pre-grasp " +
               std::to_string(st.hand[HandPlacement::kPregrasp]) +
               "); check the object's size and units against the hand's, or set "
               "grasp.require_hand_feasible: false to see the grasps with their placements";
    }
    if (st.num_grasps > 0 && st.num_output_candidates == 0) {
        // Name the filter that removed the most; each grasp is counted by its first failed filter.
        std::string name = "min_contact_separation", advice = "lower it (it is the finger width)";
        std::uint64_t most = st.removed_min_contact_separation;
        if (st.removed_max_span > most) {
            most = st.removed_max_span;
            name = "max_span";
            advice = "raise it (it is the hand's size)";
        }
        if (st.removed_unreachable > most) {
            most = st.removed_unreachable;
            name = "require_reachable";
            advice = "shorten finger_length or turn the filter off";
        }
        if (st.removed_doubtful_orientation > most &&
            st.removed_doubtful_orientation >= st.removed_facing_sensor) {
            return "all " + std::to_string(st.num_grasps) +
                   " force-closure grasps found rest a contact on a point whose normal's sign is "
                   "in "
                   "doubt (" +
                   std::to_string(st.removed_doubtful_orientation) +
                   " below grasp.min_orientation_confidence = " +
                   number_text(params.hand.min_orientation_confidence) +
                   "): the evidence for the normals' signs is sparse or contradictory (see "
                   "orient_normals' `doubtful` in stages.json); one open scan has no inside to "
                   "orient by: fuse more views or give its sensor position (`viewpoint:`), or "
                   "lower the threshold";
        }
        if (st.removed_on_edge > most && st.removed_on_edge >= st.removed_facing_sensor &&
            st.removed_on_edge >= st.removed_doubtful_orientation) {
            return "all " + std::to_string(st.num_grasps) +
                   " force-closure grasps found rest a contact on an edge or a corner (" +
                   std::to_string(st.removed_on_edge) +
                   " with a surface variation above grasp.max_surface_variation = " +
                   number_text(params.hand.max_surface_variation) +
                   "), where the estimated normal is a blur of the faces' normals: sample more "
                   "points, estimate normals from fewer neighbours, or raise the limit";
        }
        if (st.removed_facing_sensor > most) {
            return "all " + std::to_string(st.num_grasps) +
                   " force-closure grasps found rest a contact on a normal that faces the sensor "
                   "that saw it (" +
                   std::to_string(st.removed_facing_sensor) +
                   "), which a seen surface cannot have: orient the normals with orient_normals "
                   "(any method turns observed normals away from their sensor)";
        }
        return "all " + std::to_string(st.num_grasps) +
               " force-closure grasps found were removed by the hand filters (" +
               std::to_string(st.removed_min_contact_separation) + " by min_contact_separation, " +
               std::to_string(st.removed_max_span) + " by max_span, " +
               std::to_string(st.removed_unreachable) + " by require_reachable); most by grasp." +
               name + ": " + advice;
    }
    if (r.stats.num_grasps > 0)
        return "every grasp found failed the exact force-closure test (" +
               std::to_string(r.stats.failed_verification) + " of " +
               std::to_string(r.stats.verified) + ")";
    if (params.method == SearchMethod::kRandom)
        return "none of the " + std::to_string(r.stats.random_tests) +
               " random 4-sets tested is force closure; allow more tests or time";
    if (s.cells_searched == 0 && s.cells_pruned > 0)
        return "the inward normals of every cell crossed by 4 or more friction-cone axes lie in "
               "one half-space, so the positive-spanning test pruned all " +
               std::to_string(s.cells_pruned) +
               " cells; a single view shows one side of an object: fuse more views";
    if (s.cells_searched == 0)
        return "no cell is crossed by 4 or more friction-cone axes; the points may be too few or "
               "their normals may not point into the object";
    return "no 4 friction cones met at a sampled point with positively spanning forces in the " +
           std::to_string(s.cells_searched) +
           " cells searched; try more samples per cell, a larger half angle or more points";
}

nlohmann::json hand_entry(const HandInfo& info) {
    return {{"name", info.name},
            {"urdf", info.urdf},
            {"joint_names", info.joint_names},
            {"tips", info.tips},
            {"tip_radius", info.tip_radius}};
}

const char* hand_cause_name(HandPlacement::Cause c) {
    switch (c) {
        case HandPlacement::kFeasible:
            return "feasible";
        case HandPlacement::kReach:
            return "reach";
        case HandPlacement::kJointLimits:
            return "joint_limits";
        case HandPlacement::kCollision:
            return "collision";
        case HandPlacement::kPregrasp:
            return "pregrasp";
    }
    return "?";
}

nlohmann::json placement_entry(const HandPlacement& h, const HandInfo& info) {
    nlohmann::json fingers = nlohmann::json::array();
    for (const int f : h.fingers)
        fingers.push_back(f >= 0 && f < 4 ? info.tips[static_cast<std::size_t>(f)] : "");
    nlohmann::json e = {{"feasible", h.feasible()}, {"cause", hand_cause_name(h.cause)}};
    if (h.joints.empty()) return e;  // not reached: no configuration to give
    e["fingers"] = fingers;
    e["palm_pose"] = h.palm_pose;
    e["joints"] = h.joints;
    e["pregrasp_joints"] =
        h.pregrasp_joints.empty() ? nlohmann::json() : nlohmann::json(h.pregrasp_joints);
    e["tip_error"] = h.tip_error;
    e["clearance"] = h.clearance;
    return e;
}

}  // namespace

nlohmann::json grasps_document(const SurfacePoints& points, const PlanParams& params,
                               const PlanResult& result,
                               const std::vector<std::uint8_t>& point_flags, bool include_grasps) {
    const bool any_inferred = point_flags.size() == points.size() &&
                              std::any_of(point_flags.begin(), point_flags.end(),
                                          [](std::uint8_t f) { return (f & kPointInferred) != 0; });
    using nlohmann::json;
    const PlanStats& st = result.stats;
    const SearchParams& sp = params.search;
    json doc;
    doc["format"] = "fcgrasp.grasps/1";
    doc["units"] = "m";
    doc["parameters"] = {{"half_angle_deg", sp.half_angle_deg},
                         {"depth", sp.depth},
                         {"subdivision", sp.subdivision},
                         {"samples_per_cell", sp.samples_per_cell},
                         {"cube_scale", sp.cube_scale},
                         {"seed", sp.seed},
                         {"method", to_string(params.method)},
                         {"enumeration", to_string(sp.enumeration)},
                         {"time_budget_s", st.time_budget_s},
                         {"time_budget_auto", params.auto_time_budget},
                         {"max_candidates", params.max_candidates},
                         {"max_grasps", sp.max_grasps},
                         {"max_grasps_in_memory", sp.max_grasps_in_memory},
                         {"max_sample_members", sp.max_sample_members},
                         {"max_tests", params.max_tests},
                         {"output_grasps", params.output_grasps},
                         {"stream", to_string(params.stream)},
                         {"prune", params.prune},
                         {"cone_edges", params.cone_edges},
                         {"certificate_cone_edges", sp.certificate_cone_edges},
                         {"refine", params.refine.enabled},
                         {"refine_seeds", params.refine.seeds},
                         {"refine_neighbors", params.refine.neighbors},
                         {"refine_rounds", params.refine.rounds},
                         {"refine_random_tests_per_point", params.refine.random_tests_per_point},
                         {"diversity", params.hand.diversity},
                         {"inferred_weight", params.hand.inferred_weight}};
    json stats = {
        {"num_points", points.size()},
        {"num_grasps", st.num_grasps},
        {"num_grasps_estimated", st.num_grasps_estimated},
        {"streamed", st.streamed},
        {"num_output", result.grasps.size()},
        {"failed_certificate", st.failed_certificate},
        {"verified", st.verified},
        {"failed_verification", st.failed_verification},
        {"threads", sp.threads > 0 ? sp.threads : -1},
        {"first_grasp_s", st.first_grasp_s >= 0 ? json(st.first_grasp_s) : json()},
        {"search_s", st.search_s},
        {"verify_s", st.verify_s},
        {"rank_s", st.rank_s},
        {"total_s", st.total_s},
        {"ranking_exact", st.ranking_exact},
        {"top_n_proven", st.top_n_proven},
        {"refine",
         {{"seeds", st.refine.seeds},
          {"random_tests", st.refine.random_tests},
          {"random_seeds", st.refine.random_seeds},
          {"moves_tested", st.refine.moves_tested},
          {"improved", st.refine.improved},
          {"added", st.refine.added}}},
        {"refine_s", st.refine.refine_s},
        {"ranking",
         {{"support_bounds", st.num_output_candidates},
          {"descent_bounds", st.ranking_descent},
          {"circumscribed_bounds", st.ranking_circumscribed},
          {"exact_epsilon", st.ranking_exact_epsilon},
          {"zero_epsilon", st.zero_epsilon},
          {"pruned", st.ranking_pruned},
          {"tightenings", st.ranking_tightenings},
          {"revisits", st.ranking_revisits},
          {"revisited_items", st.ranking_revisited_items},
          {"candidates_peak", st.pool_peak},
          {"dropped_at_deadline", st.dropped_at_deadline}}},
        {"num_output_candidates", st.num_output_candidates},
        {"filters",
         {{"facing_sensor", {{"value", true}, {"removed", st.removed_facing_sensor}}},
          {"min_orientation_confidence",
           {{"value", params.hand.min_orientation_confidence},
            {"removed", st.removed_doubtful_orientation}}},
          {"min_observed_contacts",
           {{"value", params.hand.min_observed_contacts},
            {"removed", st.removed_too_few_observed}}},
          {"max_surface_variation",
           {{"value", params.hand.max_surface_variation}, {"removed", st.removed_on_edge}}},
          {"min_contact_separation",
           {{"value", params.hand.min_contact_separation},
            {"removed", st.removed_min_contact_separation}}},
          {"max_span", {{"value", params.hand.max_span}, {"removed", st.removed_max_span}}},
          {"require_reachable",
           {{"value", params.hand.require_reachable},
            {"finger_length", st.finger_length},
            {"removed", st.removed_unreachable}}},
          {"diversity",
           {{"value", params.hand.diversity},
            {"distance", st.diversity_distance},
            {"removed", st.removed_diversity}}}}},
        {"stopped_early", st.stopped_early.empty() ? json() : json(st.stopped_early)}};
    if (params.method == SearchMethod::kPaper) {
        stats["cells_searched"] = st.search.cells_searched;
        stats["cells_pruned"] = st.search.cells_pruned;
        stats["cells_bounded"] = st.search.cells_bounded;
        stats["samples_bounded"] = st.search.samples_bounded;
        stats["samples_capped"] = st.search.samples_capped;
        stats["cells_completed"] = st.search.cells_completed;
        stats["top_level_cells"] = st.search.top_level_cells;
        stats["raw_found"] = st.search.raw_found;
        stats["work_items"] = st.search.work_items;
        stats["work_items_done"] = st.search.work_items_done;
        stats["initial_cube"] = {{"min_corner", vec(st.search.initial_cube.min_corner)},
                                 {"side", st.search.initial_cube.side}};
    } else {
        stats["tests"] = st.random_tests;
        stats["tests_per_s"] = st.random_tests_per_s;
    }
    if (st.stopped_early == "grasp_limit")
        stats["stopped_early_note"] =
            "the search stopped at max_grasps_in_memory = " +
            std::to_string(sp.max_grasps_in_memory) +
            " distinct grasps to bound memory; the grasps are the first of the canonical order: "
            "raise grasp.max_grasps_in_memory, or bound the run with max_grasps or time_budget_s";
    else if (st.stopped_early == "hand_limit")
        stats["stopped_early_note"] =
            "the hand was given grasp.max_hand_checks = " + std::to_string(params.max_hand_checks) +
            " grasps and the rest were dropped unchecked: the output is the best of those it "
            "could make; raise max_hand_checks (0 = no limit), or check the hand's size against "
            "the object's";
    else if (st.stopped_early == "time_budget")
        stats["stopped_early_note"] =
            "the time budget ran out: the result covers the finished top-level cells only and "
            "depends on the machine's speed (it is exempt from repeatability)";
    if (params.hand_check) {
        // What the hand refused, by cause, in HandPlacement::Cause order (README, "A real hand").
        stats["hand"] = {{"checked", st.hand_checked},
                         {"feasible", st.hand[HandPlacement::kFeasible]},
                         {"reach", st.hand[HandPlacement::kReach]},
                         {"joint_limits", st.hand[HandPlacement::kJointLimits]},
                         {"collision", st.hand[HandPlacement::kCollision]},
                         {"pregrasp", st.hand[HandPlacement::kPregrasp]},
                         {"seconds", st.hand_s},
                         {"required", params.hand_required()},
                         {"max_checks", params.max_hand_checks},
                         {"limit_reached", st.hand_limit_reached},
                         {"min_contact_separation", params.hand.min_contact_separation},
                         {"max_span", params.hand.max_span}};
    }
    doc["stats"] = stats;
    if (params.hand_info) doc["hand"] = hand_entry(*params.hand_info);
    doc["torque_reference"] = {{"center", vec(result.frame.center)},
                               {"length", result.frame.length}};
    const double cos_theta =
        certificate_cos_half_angle(sp.half_angle_deg, sp.certificate_cone_edges);
    json grasps = json::array();
    const std::size_t written = include_grasps ? result.grasps.size() : 0;
    for (std::size_t k = 0; k < written; ++k) {
        const PlannedGrasp& g = result.grasps[k];
        const GraspDescription d =
            k < result.descriptions.size() ? result.descriptions[k] : GraspDescription{};
        json positions = json::array(), normals = json::array();
        for (const std::uint32_t i : g.indices) {
            positions.push_back(vec(points.positions[i]));
            normals.push_back(vec(points.normals[i]));
        }
        json forces = json::array();
        for (const Eigen::Vector3d& f : d.forces) forces.push_back(vec(f));
        json entry = {{"indices", g.indices},
                      {"positions", positions},
                      {"normals", normals},
                      {"origin", to_string(g.origin)},
                      {"concurrency_point", d.concurrency ? vec(*d.concurrency) : json()},
                      {"forces", forces},
                      {"epsilon", g.epsilon}};
        if (g.reachable)
            entry["reachable"] = {(*g.reachable)[0], (*g.reachable)[1], (*g.reachable)[2],
                                  (*g.reachable)[3]};
        if (any_inferred) {
            json observed = json::array();
            int inferred = 0;
            for (const std::uint32_t i : g.indices) {
                const bool seen = (point_flags[i] & kPointInferred) == 0;
                observed.push_back(seen);
                inferred += seen ? 0 : 1;
            }
            entry["observed"] = observed;
            entry["num_inferred"] = inferred;
            // The ranking's key: the grasps are written in descending score.
            entry["score"] = g.score();
        }
        if (g.certificate) {
            const auto l = certificate_coefficients(points, g.indices, *g.certificate, cos_theta);
            if (l) entry["certificate_lambda"] = {(*l)[0], (*l)[1], (*l)[2], (*l)[3]};
        }
        if (g.hand && params.hand_info) entry["hand"] = placement_entry(*g.hand, *params.hand_info);
        grasps.push_back(std::move(entry));
    }
    doc["grasps"] = std::move(grasps);
    if (result.grasps.empty()) doc["reason"] = describe_empty(points, result, params);
    return doc;
}

nlohmann::json merge_object_documents(
    std::vector<ObjectDocument> objects, std::size_t num_points,
    const std::vector<std::pair<std::uint32_t, std::string>>& extra_reasons) {
    using nlohmann::json;
    json doc, grasps = json::array(), entries = json::array(), hand_counts;
    std::string reasons;
    std::uint64_t found = 0;
    for (ObjectDocument& o : objects) {
        json& d = o.doc;
        json e = {
            {"id", o.id},
            {"torque_reference", d.contains("torque_reference") ? d["torque_reference"] : json()},
            {"stats", d["stats"]},
            {"grasps_written", d["grasps"].size()}};
        if (d.contains("reason")) {
            e["reason"] = d["reason"];
            reasons += (reasons.empty() ? "" : "; ") + std::string("object ") +
                       std::to_string(o.id) + ": " + d["reason"].get<std::string>();
        }
        found += d["stats"].value("num_grasps", std::uint64_t{0});
        if (d["stats"].contains("hand")) {  // the hand's counts, summed over the objects
            if (!hand_counts.is_object()) {
                hand_counts = d["stats"]["hand"];
            } else {
                for (const char* k :
                     {"checked", "feasible", "reach", "joint_limits", "collision", "pregrasp"})
                    hand_counts[k] = hand_counts[k].get<std::uint64_t>() +
                                     d["stats"]["hand"][k].get<std::uint64_t>();
                hand_counts["seconds"] = hand_counts["seconds"].get<double>() +
                                         d["stats"]["hand"]["seconds"].get<double>();
            }
        }
        for (json& g : d["grasps"]) {
            for (auto& i : g["indices"]) i = o.indices.at(i.get<std::size_t>());
            g["object"] = o.id;
            grasps.push_back(std::move(g));
        }
        if (doc.is_null()) doc = std::move(d);
        entries.push_back(std::move(e));
    }
    for (const auto& [id, why] : extra_reasons) {
        entries.push_back({{"id", id}, {"grasps_written", 0}, {"reason", why}});
        reasons += (reasons.empty() ? "" : "; ") + std::string("object ") + std::to_string(id) +
                   ": " + why;
    }
    if (doc.is_null()) doc = {{"units", "m"}, {"stats", json::object()}};
    doc["format"] = "fcgrasp.grasps/2";
    doc["objects"] = std::move(entries);
    doc["stats"]["num_points"] = num_points;
    doc["stats"]["num_grasps"] = found;
    doc["stats"]["num_output"] = grasps.size();
    doc["stats"]["num_objects"] = objects.size();
    if (hand_counts.is_object()) doc["stats"]["hand"] = hand_counts;
    doc.erase("reason");
    if (grasps.empty()) doc["reason"] = reasons.empty() ? "no object got a grasp" : reasons;
    doc["grasps"] = std::move(grasps);
    return doc;
}

void write_json_atomically(const std::string& path, const nlohmann::json& doc) {
    write_file_atomically(path, doc.dump(1) + "\n");
}

nlohmann::json read_json(const std::string& path) {
    if (!std::filesystem::exists(path))
        throw InputError(path, "file not found; expected a JSON file");
    std::ifstream in(path);
    if (!in) throw InputError(path, "cannot open the file");
    try {
        return nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
        throw InputError(path, std::string("not valid JSON: ") + e.what());
    }
}

VerifyOutcome verify_grasps_document(const nlohmann::json& doc, const std::string& subject,
                                     int cone_edges_override) {
    if (!doc.is_object() || !doc.contains("format") ||
        (doc["format"] != "fcgrasp.grasps/1" && doc["format"] != "fcgrasp.grasps/2"))
        throw InputError(subject,
                         "not a fcgrasp.grasps/1 file nor /2 (\"format\" is missing or wrong)");
    ForceClosureParams fc;
    const nlohmann::json params = doc.contains("parameters") && doc["parameters"].is_object()
                                      ? doc["parameters"]
                                      : nlohmann::json::object();
    // The cone model the grasps were ranked with, so that verify re-checks the same grasps.
    fc.cone_edges = 16;
    for (const char* key : {"cone_edges", "verify_cone_edges"})
        if (params.contains(key) && params[key].is_number_integer()) {
            fc.cone_edges = params[key].get<int>();
            break;
        }
    if (cone_edges_override != 0) fc.cone_edges = cone_edges_override;
    if (fc.cone_edges < 16)
        throw InputError("--cone-edges", "= " + std::to_string(fc.cone_edges) +
                                             " must be >= 16 (edges of the inscribed cones)");
    if (params.contains("half_angle_deg") && params["half_angle_deg"].is_number())
        fc.half_angle_deg = params["half_angle_deg"].get<double>();
    else if (params.contains("mu") && params["mu"].is_number())
        fc.half_angle_deg = std::atan(params["mu"].get<double>()) * 180.0 / M_PI;
    else
        throw InputError(subject, "parameters.half_angle_deg is missing");
    if (!(fc.half_angle_deg > 0.0 && fc.half_angle_deg < 90.0))
        throw InputError(subject, "parameters.half_angle_deg = " +
                                      std::to_string(fc.half_angle_deg) + " must be in (0, 90)");
    if (!doc.contains("grasps") || !doc["grasps"].is_array())
        throw InputError(subject, "\"grasps\" must be a list");
    const auto& grasps = doc["grasps"];
    // Force closure does not depend on the torque reference; it only needs a common one.
    WrenchFrame frame;
    if (doc.contains("torque_reference")) {
        const auto& t = doc["torque_reference"];
        const auto number = [](const nlohmann::json& v) { return v.is_number(); };
        if (!t.is_object() || !t.contains("center") || !t["center"].is_array() ||
            t["center"].size() != 3 ||
            !std::all_of(t["center"].begin(), t["center"].end(), number) || !t.contains("length") ||
            !t["length"].is_number())
            throw InputError(subject, "torque_reference must be {center: [x, y, z], length: > 0}");
        frame.center = Eigen::Vector3d(t["center"][0].get<double>(), t["center"][1].get<double>(),
                                       t["center"][2].get<double>());
        frame.length = t["length"].get<double>();
        if (!frame.center.allFinite() || !std::isfinite(frame.length) || !(frame.length > 0))
            throw InputError(subject, "torque_reference must be finite with length > 0");
    }
    VerifyOutcome out;
    out.params = fc;
    out.passed.reserve(grasps.size());
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const std::string where = "grasps[" + std::to_string(i) + "].";
        if (!grasps[i].contains("positions") || !grasps[i].contains("normals"))
            throw InputError(subject, where + "positions and normals are required");
        const auto x = rows4(grasps[i]["positions"], subject, where + "positions");
        const auto n = rows4(grasps[i]["normals"], subject, where + "normals");
        out.passed.push_back(test_force_closure(x, n, frame, fc).force_closure);
    }
    return out;
}

}  // namespace fcgrasp
