// fcgrasp grasp IN.pcd -o OUT.json: the search, certification, exact verification and ranking.
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>

#include "apps/commands.hpp"
#include "geometry/cloud.hpp"
#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "hand/hand_params.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "pipeline/config.hpp"

namespace fcgrasp {

Command add_grasp_command(CLI::App& app) {
    struct Options {
        std::string input, output, method = "paper", enumeration = "direct", time_budget = "0";
        double mu = 0.0;
        PlanParams plan;
        bool quiet = false;
        bool no_diversity = false;
        bool no_refine = false, no_stream = false, no_prune = false;
        std::string hand, require_hand = "auto";
    };
    auto o = std::make_shared<Options>();
    SearchParams& s = o->plan.search;
    CLI::App* cmd = app.add_subcommand(
        "grasp",
        "Find force-closure grasps of points with inward normals (PCD with x y z "
        "normal_x normal_y normal_z) and write them, ranked by epsilon, as JSON");
    cmd->add_option("input", o->input, "input PCD (ascii, binary or binary_compressed)")
        ->required();
    cmd->add_option("-o,--output", o->output, "output grasps JSON (fcgrasp.grasps/1)")->required();
    auto* half = cmd->add_option("--half-angle-deg", s.half_angle_deg,
                                 "friction cone half angle, degrees, in (0, 90)")
                     ->capture_default_str();
    CLI::Option* mu = cmd->add_option("--mu", o->mu,
                                      "friction coefficient instead of the half angle (θ = atan μ)")
                          ->excludes(half);
    cmd->add_option("--depth", s.depth, "recursion depth D")->capture_default_str();
    cmd->add_option("--subdivision", s.subdivision, "cells per side m")->capture_default_str();
    cmd->add_option("--samples-per-cell", s.samples_per_cell, "random points K per cell")
        ->capture_default_str();
    cmd->add_option("--cube-scale", s.cube_scale,
                    "initial cube side / longest side of the points' bounding box")
        ->capture_default_str();
    cmd->add_option("--seed", s.seed, "random seed")->capture_default_str();
    cmd->add_option("--threads", s.threads, "worker threads, 0 = all cores")->capture_default_str();
    cmd->add_option("--method", o->method, "paper (the grid search) or random (baseline)")
        ->capture_default_str();
    cmd->add_option("--enumeration", o->enumeration,
                    "find_equilibrium_grasps: direct, range-search or brute-force")
        ->capture_default_str();
    cmd->add_option("--time-budget-s", o->time_budget,
                    "stop after this many seconds, 0 = none; auto = none up to 2000 points and "
                    "20 s above (fcgrasp run's default)")
        ->capture_default_str();
    cmd->add_option("--max-grasps", s.max_grasps,
                    "stop after the first N grasps of the canonical order, 0 = all")
        ->capture_default_str();
    cmd->add_option("--max-grasps-in-memory", s.max_grasps_in_memory,
                    "memory guard: stop (\"grasp_limit\") at this many grasps held")
        ->capture_default_str();
    cmd->add_option("--max-sample-members", s.max_sample_members,
                    "enumerate at most this many members of a sample point (a reproducible random "
                    "subset where many axes meet), 0 = all")
        ->capture_default_str();
    cmd->add_option("--max-tests", o->plan.max_tests, "random method: 4-sets to test")
        ->capture_default_str();
    cmd->add_option("--output-grasps", o->plan.output_grasps,
                    "how many of the best grasps (by epsilon) to write, 0 = all")
        ->capture_default_str();
    cmd->add_option("--cone-edges", o->plan.cone_edges,
                    "edges of the inscribed friction cones of the exact test and epsilon, 16..64")
        ->capture_default_str();
    cmd->add_option("--min-observed-contacts", o->plan.hand.min_observed_contacts,
                    "drop grasps with fewer contacts on observed points than this (0..4), when "
                    "the file has an observed field (points.pcd of a completed single view)")
        ->capture_default_str();
    cmd->add_option("--inferred-weight", o->plan.hand.inferred_weight,
                    "rank by epsilon x this^(inferred contacts), in (0, 1], 1 = epsilon alone "
                    "(with an observed field)")
        ->capture_default_str();
    cmd->add_option("--max-surface-variation", o->plan.hand.max_surface_variation,
                    "drop grasps with a contact whose surface_variation field (points.pcd of "
                    "fcgrasp run) is above this or 4x the points' median, whichever is larger: "
                    "an edge or a corner; 0 = off")
        ->capture_default_str();
    cmd->add_option("--min-orientation-confidence", o->plan.hand.min_orientation_confidence,
                    "drop grasps with a contact whose orientation_confidence field (as in the "
                    "points.pcd of fcgrasp run) is below this, 0 = off; a file without the field "
                    "is not filtered")
        ->capture_default_str();
    cmd->add_flag("--no-diversity", o->no_diversity,
                  "write near-duplicates too (by default no two written grasps share three "
                  "contacts' neighbourhoods)");
    cmd->add_option("--refine-seeds", o->plan.refine.seeds, "how many of the best grasps to refine")
        ->capture_default_str();
    cmd->add_option("--refine-neighbors", o->plan.refine.neighbors,
                    "refinement: candidate points per contact (its nearest)")
        ->capture_default_str();
    cmd->add_option("--refine-rounds", o->plan.refine.rounds, "refinement: moves per grasp at most")
        ->capture_default_str();
    cmd->add_option("--refine-random-tests-per-point", o->plan.refine.random_tests_per_point,
                    "refinement: random 4-sets tested for more seeds, per point (the best "
                    "force-closure ones are refined beside the search's best), 0 = none")
        ->capture_default_str();
    cmd->add_flag("--no-refine", o->no_refine,
                  "write the ranked grasps as found (by default the best are refined: contacts "
                  "moved to neighbouring points while epsilon grows)");
    cmd->add_flag("--no-stream", o->no_stream,
                  "collect every grasp before ranking, in the canonical order (by default the "
                  "grasps are ranked as they are found, best cells first, in bounded memory, "
                  "unless --no-prune is given and the run has no time budget and at most 1500 "
                  "points)");
    cmd->add_flag("--no-prune", o->no_prune,
                  "enumerate every cell and sample point of the streaming search (by default "
                  "those whose proven bound is below the output's threshold are skipped; the "
                  "output is the same)");
    cmd->add_option("--hand", o->hand,
                    "write only grasps this hand can make (allegro_right, or a URDF whose four "
                    "leaf links are the tips), each with its palm pose and joints; the hand must "
                    "not penetrate the file's points");
    cmd->add_option("--require-hand-feasible", o->require_hand,
                    "with --hand: auto or true (only feasible grasps) or false (the top grasps "
                    "by epsilon, each with its placement)")
        ->capture_default_str();
    cmd->add_flag("-q,--quiet", o->quiet, "no summary on stderr");

    return [o, mu]() {
        PlanParams& plan = o->plan;
        if (mu->count() > 0) {
            if (!(o->mu > 0.0) || !std::isfinite(o->mu))
                throw InputError("mu", "= " + std::to_string(o->mu) + " must be > 0");
            plan.search.half_angle_deg = std::atan(o->mu) * 180.0 / 3.14159265358979323846;
        }
        if (o->time_budget == "auto") {
            plan.auto_time_budget = true;
            plan.search.time_budget_s = 0.0;
        } else {
            char* end = nullptr;
            const double t = std::strtod(o->time_budget.c_str(), &end);
            if (o->time_budget.empty() || *end != '\0' || !std::isfinite(t) || t < 0.0)
                throw InputError("time-budget-s", "'" + o->time_budget +
                                                      "' is not a number of seconds >= 0 or auto");
            plan.search.time_budget_s = t;
        }
        if (o->no_diversity) plan.hand.diversity = false;
        if (o->no_refine) plan.refine.enabled = false;
        if (o->no_stream) plan.stream = PlanParams::Stream::kNever;
        if (o->no_prune) plan.prune = false;
        plan.method = parse_search_method(o->method);
        plan.search.enumeration = parse_enumeration_method(o->enumeration);
        plan.search.cancel = &g_interrupted;
        plan.validate();
        std::vector<PointField> fields;
        const SurfacePoints points = read_surface_points_pcd(o->input, &fields);
        const std::vector<std::uint8_t> flags =
            point_flags_from_fields(fields, points.size(), plan);
        if (o->require_hand != "auto" && o->require_hand != "true" && o->require_hand != "false")
            throw InputError("require-hand-feasible",
                             "'" + o->require_hand + "' must be auto, true or false");
        if (o->require_hand != "auto") plan.require_hand_feasible = o->require_hand == "true";
        if (plan.require_hand_feasible.value_or(false) && o->hand.empty())
            throw InputError("require-hand-feasible", "= true needs --hand");
        if (!o->hand.empty()) {
            // The model before the search: a bad URDF fails at once.
            auto model = std::make_shared<const hand::HandModel>(
                hand::HandModel::load(hand_spec(o->hand, ".", "hand")));
            auto obstacles = std::make_shared<hand::Obstacles>();
            obstacles->add_points(points.positions);
            obstacles->finish();
            hand::attach_hand(plan, model, std::move(obstacles));
        }
        // The search names what is wrong with the points ("points: ..."); the user knows the file.
        const auto plan_for = [&](const SurfacePoints& p, const std::vector<std::uint8_t>& f) {
            try {
                return plan_grasps(p, plan, {}, f);
            } catch (const InputError& e) {
                if (e.subject() != "points" && e.subject() != "normals") throw;
                throw InputError(o->input, e.subject() + ": " + e.message());
            }
        };
        // A points.pcd of several objects (its `object` field): each is grasped apart, so that no
        // grasp mixes two objects.
        const std::vector<float>* object = nullptr;
        for (const PointField& f : fields)
            if (f.name == kObjectField) object = &f.values;
        PlanResult result;
        nlohmann::json doc;
        if (object) {
            std::map<std::uint32_t, std::vector<std::uint32_t>> members;
            for (std::uint32_t i = 0; i < object->size(); ++i)
                members[static_cast<std::uint32_t>((*object)[i])].push_back(i);
            std::vector<ObjectDocument> docs;
            std::uint64_t found = 0, failed = 0;
            for (auto& [id, idx] : members) {
                SurfacePoints p;
                std::vector<std::uint8_t> f;
                for (const std::uint32_t i : idx) {
                    p.positions.push_back(points.positions[i]);
                    p.normals.push_back(points.normals[i]);
                    if (!flags.empty()) f.push_back(flags[i]);
                }
                ObjectDocument od;
                od.id = id;
                od.indices = idx;
                if (p.size() >= 4) {
                    const PlanResult r = plan_for(p, f);
                    found += r.stats.num_grasps;
                    failed += r.stats.failed_verification;
                    od.doc = grasps_document(p, plan, r, f);
                    if (g_interrupted) break;
                } else {
                    od.doc = {{"stats", {{"num_points", p.size()}, {"num_grasps", 0}}},
                              {"grasps", nlohmann::json::array()},
                              {"reason", "fewer than 4 points"}};
                }
                docs.push_back(std::move(od));
            }
            doc = merge_object_documents(std::move(docs), points.size());
            result.stats.num_grasps = found;
            result.stats.failed_verification = failed;
        } else {
            result = plan_for(points, flags);
            doc = grasps_document(points, plan, result, flags);
        }
        if (g_interrupted) {
            std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C, nothing written"
                      << std::endl;
            return 130;
        }
        write_json_atomically(o->output, doc);
        if (!o->quiet) {
            const PlanStats& st = result.stats;
            std::cerr << "fcgrasp grasp: " << points.size() << " points, " << st.num_grasps
                      << " grasps found, " << doc["grasps"].size() << " written to " << o->output
                      << (object ? " from " + std::to_string(doc["objects"].size()) + " objects"
                                 : "")
                      << " (" << st.failed_verification << " failed the exact test) in "
                      << st.total_s << " s"
                      << (st.stopped_early.empty() ? "" : ", stopped early: " + st.stopped_early)
                      << std::endl;
        }
        if (result.stats.stopped_early == "grasp_limit")
            std::cerr << "fcgrasp grasp: note: the search stopped at its memory guard of "
                      << plan.search.max_grasps_in_memory << " grasps held (about "
                      << static_cast<double>(plan.search.max_grasps_in_memory) *
                             kPlanBytesPerGrasp / 1e9
                      << " GB); the grasps kept are a prefix of the canonical order. Raise "
                         "--max-grasps-in-memory if the machine has the memory, or bound the "
                         "run with --max-grasps, --time-budget-s or a smaller --depth"
                      << std::endl;
        return 0;
    };
}

}  // namespace fcgrasp
