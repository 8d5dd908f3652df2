#include "pipeline/config.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grasp/error.hpp"
#include "pipeline/source.hpp"
#include "pipeline/sources/depth.hpp"
#include "pipeline/sources/scan.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

std::string resolve(const std::string& base, const std::string& p) {
    if (p.empty() || fs::path(p).is_absolute()) return p;
    return (fs::path(base) / p).lexically_normal().string();
}

/// Resolves the path under `key` of the map `node`; values of another kind are left to the
/// reader of the key, which reports them.
void resolve_key(YAML::Node node, const char* key, const std::string& base) {
    if (node.IsMap() && node[key] && node[key].IsScalar())
        node[key] = resolve(base, node[key].Scalar());
}

void resolve_source_paths(YAML::Node source, const std::string& base) {
    for (const char* key :
         {"path", "depth", "mask", "object_mask", "intrinsics", "trajectory", "conf"})
        resolve_key(source, key, base);
    for (const char* list : {"scans", "frames"})
        if (source[list] && source[list].IsSequence())
            for (YAML::Node item : source[list])
                for (const char* key : {"path", "depth", "mask"}) resolve_key(item, key, base);
}

/// Runs `f`; an InputError it throws gets the config line of `node` in front of its subject
/// ("line 4: voxel_downsample"). Nodes made by --set have no line.
template <class F>
auto at_line(const YAML::Node& node, F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const InputError& e) {
        if (yaml_line(node) == 0 || e.subject().rfind("line ", 0) == 0) throw;
        throw InputError(yaml_subject(node, e.subject()), e.message());
    }
}

// Aliases let a few lines of YAML name a graph whose expansion (YAML::Clone, iteration) is
// exponential; a config has a few hundred nodes, so the walk stops at a generous bound.
constexpr std::size_t kMaxConfigNodes = 100000;

// A config nests a few levels; an alias can refer to its own node (a cycle, found by
// fuzz_config), so the walk is bounded in depth as well as in nodes.
constexpr int kMaxConfigDepth = 64;

void check_node_count(const YAML::Node& node, std::size_t& count, const std::string& subject,
                      int depth = 0) {
    if (++count > kMaxConfigNodes) {
        throw InputError(subject,
                         "has more than 100000 YAML nodes (counting aliases expanded); "
                         "a pipeline config is a few hundred");
    }
    if (depth > kMaxConfigDepth) {
        throw InputError(subject, "line " + std::to_string(node.Mark().line + 1) +
                                      ": nested more than 64 levels deep (an alias that refers "
                                      "to itself?)");
    }
    if (node.IsSequence()) {
        for (const auto& item : node) check_node_count(item, count, subject, depth + 1);
    } else if (node.IsMap()) {
        for (const auto& kv : node) {
            check_node_count(kv.first, count, subject, depth + 1);
            check_node_count(kv.second, count, subject, depth + 1);
        }
    }
}

std::string shipped_names() {
    std::string names;
    for (const std::string& n : hand::shipped_hand_names())
        names += (names.empty() ? "" : ", ") + n;
    return names;
}

PlanParams parse_grasp(const YAML::Node& g) {
    PlanParams p;
    p.auto_time_budget = true;  // a pipeline's default: time_budget_s: auto
    if (!g || g.IsNull()) return p;
    yaml_require_map(g, "grasp", "a map of key: value like {depth: 4}");
    SearchParams& s = p.search;
    bool has_half = false, has_mu = false;
    for (const auto& kv : g) {
        const std::string key = yaml_key(kv.first, "grasp");
        const std::string where = "grasp." + key;
        const YAML::Node& v = kv.second;
        if (key == "half_angle_deg") {
            s.half_angle_deg = yaml_scalar<double>(v, where, "a number");
            has_half = true;
        } else if (key == "mu") {
            const double mu = yaml_scalar<double>(v, where, "a number");
            if (!(mu > 0.0) || !std::isfinite(mu)) throw InputError(where, "must be > 0");
            s.half_angle_deg = std::atan(mu) * 180.0 / 3.14159265358979323846;
            has_mu = true;
        } else if (key == "depth") {
            s.depth = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "subdivision") {
            s.subdivision = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "samples_per_cell") {
            s.samples_per_cell = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "cube_scale") {
            s.cube_scale = yaml_scalar<double>(v, where, "a number");
        } else if (key == "seed") {
            s.seed = yaml_scalar<std::uint64_t>(v, where, "an integer");
        } else if (key == "threads") {
            s.threads = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "time_budget_s") {
            if (v.IsScalar() && v.Scalar() == "auto") {
                p.auto_time_budget = true;
                s.time_budget_s = 0.0;
            } else {
                s.time_budget_s = yaml_scalar<double>(v, where, "a number of seconds or auto");
                p.auto_time_budget = false;
            }
        } else if (key == "max_candidates") {
            p.max_candidates = yaml_scalar<std::size_t>(v, where, "an integer");
        } else if (key == "max_grasps") {
            s.max_grasps = yaml_scalar<std::uint64_t>(v, where, "an integer");
        } else if (key == "max_sample_members") {
            s.max_sample_members = yaml_scalar<int>(v, where, "an integer, 0 = all");
        } else if (key == "max_grasps_in_memory") {
            s.max_grasps_in_memory = yaml_scalar<std::uint64_t>(v, where, "an integer");
        } else if (key == "enumeration") {
            s.enumeration =
                parse_enumeration_method(yaml_scalar<std::string>(v, where, "a string"));
        } else if (key == "method") {
            p.method = parse_search_method(yaml_scalar<std::string>(v, where, "a string"));
        } else if (key == "max_tests") {
            p.max_tests = yaml_scalar<std::uint64_t>(v, where, "an integer");
        } else if (key == "output_grasps") {
            p.output_grasps = yaml_scalar<std::uint64_t>(v, where, "an integer");
        } else if (key == "min_contact_separation") {
            p.hand.min_contact_separation = yaml_scalar<double>(v, where, "a distance in metres");
        } else if (key == "max_span") {
            p.hand.max_span = yaml_scalar<double>(v, where, "a distance in metres");
        } else if (key == "require_reachable") {
            p.hand.require_reachable = yaml_scalar<bool>(v, where, "true or false");
        } else if (key == "finger_length") {
            p.hand.finger_length = yaml_scalar<double>(v, where, "a distance in metres");
        } else if (key == "diversity") {
            p.hand.diversity = yaml_scalar<bool>(v, where, "true or false");
        } else if (key == "diversity_distance") {
            p.hand.diversity_distance = yaml_scalar<double>(v, where, "a distance in metres");
        } else if (key == "min_observed_contacts") {
            p.hand.min_observed_contacts = yaml_scalar<int>(v, where, "an integer 0..4");
        } else if (key == "max_surface_variation") {
            p.hand.max_surface_variation = yaml_scalar<double>(v, where, "a number in [0, 1/3]");
        } else if (key == "inferred_weight") {
            p.hand.inferred_weight = yaml_scalar<double>(v, where, "a number in (0, 1]");
        } else if (key == "min_orientation_confidence") {
            p.hand.min_orientation_confidence = yaml_scalar<double>(v, where, "a number in [0, 1]");
        } else if (key == "stream") {
            p.stream = parse_stream(yaml_scalar<std::string>(v, where, "auto, true or false"));
        } else if (key == "prune") {
            p.prune = yaml_scalar<bool>(v, where, "true or false");
        } else if (key == "max_hand_checks") {
            p.max_hand_checks = yaml_scalar<std::uint64_t>(v, where, "an integer >= 0");
        } else if (key == "require_hand_feasible") {
            const std::string r = yaml_scalar<std::string>(v, where, "auto, true or false");
            if (r == "true")
                p.require_hand_feasible = true;
            else if (r == "false")
                p.require_hand_feasible = false;
            else if (r != "auto")
                throw InputError(where, "'" + r + "' must be auto, true or false");
        } else if (key == "cone_edges") {
            p.cone_edges = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "refine") {
            p.refine.enabled = yaml_scalar<bool>(v, where, "true or false");
        } else if (key == "refine_seeds") {
            p.refine.seeds = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "refine_neighbors") {
            p.refine.neighbors = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "refine_rounds") {
            p.refine.rounds = yaml_scalar<int>(v, where, "an integer");
        } else if (key == "refine_random_tests_per_point") {
            p.refine.random_tests_per_point = yaml_scalar<double>(v, where, "a number");
        } else {
            throw InputError(
                where,
                "unknown key; known keys: half_angle_deg, mu, depth, "
                "subdivision, samples_per_cell, cube_scale, seed, threads, "
                "time_budget_s, max_grasps, max_grasps_in_memory, max_sample_members, enumeration, "
                "method, max_tests, "
                "output_grasps, stream, max_candidates, prune, require_hand_feasible, "
                "max_hand_checks, "
                "cone_edges, "
                "min_contact_separation, "
                "max_span, require_reachable, "
                "finger_length, diversity, diversity_distance, min_orientation_confidence, "
                "min_observed_contacts, inferred_weight, max_surface_variation, refine, "
                "refine_seeds, "
                "refine_neighbors, refine_rounds, refine_random_tests_per_point");
        }
    }
    if (has_half && has_mu) throw InputError("grasp.mu", "give half_angle_deg or mu, not both");
    p.validate();
    return p;
}

YAML::Node resolved_grasp(const PlanParams& p) {
    YAML::Node g;
    g["half_angle_deg"] = yaml_number(p.search.half_angle_deg);
    g["depth"] = p.search.depth;
    g["subdivision"] = p.search.subdivision;
    g["samples_per_cell"] = p.search.samples_per_cell;
    g["cube_scale"] = yaml_number(p.search.cube_scale);
    g["seed"] = p.search.seed;
    g["threads"] = p.search.threads;
    if (p.auto_time_budget && p.search.time_budget_s == 0.0)
        g["time_budget_s"] = "auto";
    else
        g["time_budget_s"] = yaml_number(p.search.time_budget_s);
    g["max_grasps"] = p.search.max_grasps;
    g["max_grasps_in_memory"] = p.search.max_grasps_in_memory;
    g["max_sample_members"] = p.search.max_sample_members;
    g["enumeration"] = to_string(p.search.enumeration);
    g["method"] = to_string(p.method);
    g["max_tests"] = p.max_tests;
    g["output_grasps"] = p.output_grasps;
    g["stream"] = to_string(p.stream);
    g["max_candidates"] = p.max_candidates;
    g["prune"] = p.prune;
    g["require_hand_feasible"] =
        p.require_hand_feasible ? (*p.require_hand_feasible ? "true" : "false") : "auto";
    g["max_hand_checks"] = p.max_hand_checks;
    g["cone_edges"] = p.cone_edges;
    g["refine"] = p.refine.enabled;
    g["refine_seeds"] = p.refine.seeds;
    g["refine_neighbors"] = p.refine.neighbors;
    g["refine_rounds"] = p.refine.rounds;
    g["refine_random_tests_per_point"] = p.refine.random_tests_per_point;
    g["min_contact_separation"] = yaml_number(p.hand.min_contact_separation);
    g["max_span"] = yaml_number(p.hand.max_span);
    g["require_reachable"] = p.hand.require_reachable;
    g["finger_length"] = yaml_number(p.hand.finger_length);
    g["diversity"] = p.hand.diversity;
    g["diversity_distance"] = yaml_number(p.hand.diversity_distance);
    g["min_orientation_confidence"] = yaml_number(p.hand.min_orientation_confidence);
    g["min_observed_contacts"] = p.hand.min_observed_contacts;
    g["inferred_weight"] = yaml_number(p.hand.inferred_weight);
    g["max_surface_variation"] = yaml_number(p.hand.max_surface_variation);
    return g;
}

/// `hand:` (issue 27): a shipped hand's name or a URDF path, or a map of urdf, tips,
/// tip_radius, package_dirs and name (a shipped name gives the defaults of the other keys).
hand::HandSpec parse_hand_section(const YAML::Node& h, const std::string& base) {
    if (h.IsScalar()) return hand_spec(h.Scalar(), base, "hand");
    yaml_require_map(h, "hand",
                     "a shipped hand's name, a URDF path, or a map like "
                     "{urdf: hand.urdf, tips: [a, b, c, d]}");
    hand::HandSpec spec;
    if (h["name"]) {
        const std::string name = yaml_scalar<std::string>(h["name"], "hand.name", "a name");
        if (const auto shipped = hand::shipped_hand(name)) spec = *shipped;
        spec.name = name;
    }
    for (const auto& kv : h) {
        const std::string key = yaml_key(kv.first, "hand");
        const std::string where = "hand." + key;
        const YAML::Node& v = kv.second;
        if (key == "name") {
            continue;
        } else if (key == "urdf") {
            spec.urdf = resolve(base, yaml_path(v, where));
            if (!h["package_dirs"]) spec.package_dirs.clear();
        } else if (key == "tips") {
            yaml_require_list(v, where, "four fingertip link names");
            if (v.size() != 4)
                throw InputError(where, "has " + std::to_string(v.size()) +
                                            " links; give four fingertip link names");
            for (std::size_t i = 0; i < 4; ++i)
                spec.tips[i] = yaml_scalar<std::string>(v[i], where, "a link name");
        } else if (key == "tip_radius") {
            spec.tip_radius = yaml_scalar<double>(v, where, "a radius in metres");
            if (!(spec.tip_radius > 0.0) || !std::isfinite(spec.tip_radius))
                throw InputError(where,
                                 "must be > 0 (metres); leave it out for the tip links' "
                                 "collision spheres");
        } else if (key == "package_dirs") {
            yaml_require_list(v, where, "folders where package:// paths resolve");
            spec.package_dirs.clear();
            for (const auto& d : v) spec.package_dirs.push_back(resolve(base, yaml_path(d, where)));
        } else {
            throw InputError(where,
                             "unknown key; known keys: name, urdf, tips, tip_radius, "
                             "package_dirs");
        }
    }
    if (spec.urdf.empty())
        throw InputError(
            "hand", "needs urdf: (a URDF path) or name: (a shipped hand: " + shipped_names() + ")");
    return spec;
}

YAML::Node resolved_hand(const hand::HandSpec& spec) {
    YAML::Node h;
    h["name"] = spec.name;
    h["urdf"] = spec.urdf;
    for (const std::string& t : spec.tips) h["tips"].push_back(t);
    if (spec.tip_radius > 0.0) h["tip_radius"] = yaml_number(spec.tip_radius);
    for (const std::string& d : spec.package_dirs) h["package_dirs"].push_back(d);
    return h;
}

/// `--set KEY=VALUE`: KEY is a dotted path; under `stages` the second part is a stage name (its
/// first occurrence) or an index.
void apply_override(YAML::Node root, const std::string& assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw InputError("--set", "'" + assignment + "' must be KEY=VALUE");
    const std::string key = assignment.substr(0, eq);
    YAML::Node value;
    try {
        value = YAML::Load(assignment.substr(eq + 1));
    } catch (const YAML::Exception& e) {
        throw InputError("--set " + key, std::string("value is not YAML: ") + e.what());
    }
    std::vector<std::string> parts;
    std::stringstream ss(key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    if (parts.size() < 2) throw InputError("--set " + key, "KEY must look like grasp.depth");
    if (parts[0] == "stages") {
        if (parts.size() != 3) throw InputError("--set " + key, "use stages.<name or index>.<key>");
        YAML::Node stages = root["stages"];
        if (!stages.IsSequence()) throw InputError("--set " + key, "the config has no stages");
        for (std::size_t i = 0; i < stages.size(); ++i) {
            const YAML::Node item = stages[i];
            if (!item.IsMap() || item.size() != 1) continue;
            const std::string name = yaml_key(
                item.begin()->first, "stages[" + std::to_string(i) + "]", "a stage name (string)");
            if (name == parts[1] || std::to_string(i) == parts[1]) {
                YAML::Node params = item.begin()->second;
                if (!params.IsMap()) {
                    stages[i][name] = YAML::Node(YAML::NodeType::Map);
                    params = stages[i][name];
                }
                params[parts[2]] = value;
                return;
            }
        }
        throw InputError("--set " + key, "no stage named or numbered '" + parts[1] + "'");
    }
    if (parts[0] != "grasp" && parts[0] != "source" && parts[0] != "output")
        throw InputError("--set " + key, "KEY must start with source, stages, grasp or output");
    YAML::Node node = root[parts[0]];
    if (!node || node.IsNull()) {
        root[parts[0]] = YAML::Node(YAML::NodeType::Map);
        node = root[parts[0]];
    }
    std::string walked = parts[0];
    for (std::size_t i = 1; i < parts.size(); ++i) {
        if (node.IsDefined() && !node.IsNull() && !node.IsMap())
            throw InputError("--set " + key, walked + " is " + yaml_shown(node) + ", not a map");
        if (i + 1 == parts.size()) break;
        node = node[parts[i]];
        walked += "." + parts[i];
    }
    node[parts.back()] = value;
}

const char* field_name(std::uint32_t f) {
    switch (f) {
        case kFieldNormals:
            return "normals";
        case kFieldInwardNormals:
            return "inward normals";
        case kFieldSensors:
            return "sensor positions (a depth image, a pose or a PCD VIEWPOINT)";
        case kFieldSensorAxes:
            return "camera optical axes (a depth image)";
    }
    return "?";
}

const char* context_name(std::uint32_t item) {
    switch (item) {
        case kContextSupportPlane:
            return "a removed support plane (remove_plane)";
        case kContextDensePoints:
            return "the dense points (voxel_downsample)";
        case kContextDepthImages:
            return "depth images (a depth source)";
    }
    return "?";
}

/// parse_grasp's errors name the key ("grasp.depth" or, from validate(), "depth"); this puts the
/// key's line in front.
template <class F>
PlanParams at_grasp_key(const YAML::Node& grasp, F&& f) {
    try {
        return f();
    } catch (const InputError& e) {
        std::string key = e.subject().rfind("grasp.", 0) == 0 ? e.subject().substr(6) : e.subject();
        if (!grasp || !grasp.IsMap() || !grasp[key]) throw;
        const std::string subject = "grasp." + key;
        at_line(grasp[key], [&]() -> int { throw InputError(subject, e.message()); });
        throw;
    }
}

/// A depth source's intrinsics, checked here so that a bad value is reported before any image
/// is read (the file form is checked when it is read).
void check_depth_source(const YAML::Node& source) {
    if (!source["type"].IsScalar() || source["type"].Scalar() != "depth") return;
    const YAML::Node k = source["intrinsics"];
    if (!k) {
        at_line(source, [&]() -> int {
            throw InputError("source.intrinsics",
                             "missing: give {fx, fy, cx, cy} or a CameraInfo YAML / JSON file");
        });
    }
    if (!k.IsMap()) return;
    Intrinsics intrinsics;
    double* values[] = {&intrinsics.fx, &intrinsics.fy, &intrinsics.cx, &intrinsics.cy};
    const char* names[] = {"fx", "fy", "cx", "cy"};
    for (int i = 0; i < 4; ++i) {
        const std::string where = std::string("source.intrinsics.") + names[i];
        if (!k[names[i]]) at_line(k, [&]() -> int { throw InputError(where, "missing"); });
        *values[i] = at_line(k[names[i]],
                             [&] { return yaml_scalar<double>(k[names[i]], where, "a number"); });
    }
    at_line(k, [&] {
        try {
            intrinsics.validate();
        } catch (const InputError& e) {
            throw InputError("source." + e.subject(), e.message());
        }
    });
}

/// The source type's context items.
std::uint32_t source_context(const YAML::Node& source) {
    const YAML::Node type = source["type"];
    return type && type.IsScalar() && type.Scalar() == "depth" ? kContextDepthImages : 0u;
}

}  // namespace

void check_contract(const StageContract& contract, const std::string& stage, std::uint32_t& fields,
                    std::uint32_t& context) {
    for (std::uint32_t f = 1; f <= kFieldSensorAxes; f <<= 1) {
        if ((contract.needs & f) && !(fields & f))
            throw InputError(stage, std::string("needs ") + field_name(f) +
                                        ", which neither the source nor an earlier stage makes");
    }
    for (std::uint32_t item = 1; item <= kContextDepthImages; item <<= 1) {
        if ((contract.reads & item) && !(context & item))
            throw InputError(stage, std::string("reads ") + context_name(item) +
                                        ", which neither the source nor an earlier stage adds");
    }
    fields = (fields & ~contract.removes) | contract.makes;
    context |= contract.adds;
}

namespace {

PipelineConfig build(YAML::Node root, const std::string& subject, const std::string& base,
                     const std::vector<std::string>& overrides) {
    if (!root.IsMap()) throw InputError(subject, "the config must be a YAML map");
    for (const auto& kv : root) {
        const std::string key =
            yaml_key(kv.first, "top level", "source, stages, grasp, hand or output");
        if (key != "source" && key != "stages" && key != "grasp" && key != "hand" &&
            key != "output")
            throw InputError(subject, "line " + std::to_string(kv.first.Mark().line + 1) +
                                          ": unknown top-level key '" + key +
                                          "'; known keys: source, stages, grasp, hand, output");
    }
    for (const auto& o : overrides) apply_override(root, o);

    PipelineConfig c;
    c.base_dir = base;
    if (!root["source"] || root["source"].IsNull() ||
        (root["source"].IsMap() && !root["source"]["type"]))
        throw InputError("source", "missing: give `source: {type: pcd|ply|mesh|depth|torus, ...}`");
    yaml_require_map(root["source"], "source", "a map like {type: pcd, path: scan.pcd}");
    // Checked here, on the loaded YAML that knows the lines; the copy below has none.
    check_source_values(root["source"]);
    c.source = YAML::Clone(root["source"]);
    resolve_source_paths(c.source, base);

    YAML::Node resolved_stages(YAML::NodeType::Sequence);
    const YAML::Node stages = root["stages"];
    if (stages && !stages.IsNull())
        yaml_require_list(stages, "stages", "a list of `- name: {params}`");
    check_depth_source(root["source"]);
    std::uint32_t fields = source_fields(c.source);
    std::uint32_t context = source_context(c.source);
    if (stages) {
        for (std::size_t i = 0; i < stages.size(); ++i) {
            const YAML::Node item = stages[i];
            const std::string where = "stages[" + std::to_string(i) + "]";
            if (item.IsScalar()) {
                c.stages.push_back(
                    at_line(item, [&] { return make_stage(item.Scalar(), YAML::Node()); }));
            } else if (item.IsMap() && item.size() == 1) {
                const std::string name =
                    yaml_key(item.begin()->first, where, "a stage name (string)");
                // Only orient_normals has a path to resolve; the others keep their lines.
                YAML::Node params = item.begin()->second;
                if (name == "orient_normals") {
                    params = YAML::Clone(params);
                    resolve_key(params, "mesh", base);
                }
                c.stages.push_back(at_line(item, [&] { return make_stage(name, params); }));
            } else {
                throw_wrong_kind(item, where, "a stage `- name: {params}` or `- name`");
            }
            const PipelineStage& stage = *c.stages.back();
            check_contract(stage.contract(), where + " " + stage.name(), fields, context);
            YAML::Node entry;
            entry[stage.name()] = stage.resolved();
            resolved_stages.push_back(entry);
        }
    }
    c.grasp = at_grasp_key(root["grasp"], [&] { return parse_grasp(root["grasp"]); });
    if (root["hand"] && !root["hand"].IsNull()) c.hand = parse_hand_section(root["hand"], base);
    if (root["output"]) {
        const YAML::Node out = root["output"];
        yaml_require_map(out, "output", "a map like {dir: out}");
        for (const auto& kv : out) {
            const std::string key = yaml_key(kv.first, "output");
            if (key != "dir" && key != "empty_result")
                throw InputError(yaml_subject(kv.first, "output." + key),
                                 "unknown key; known keys: dir, empty_result");
        }
        if (out["dir"]) c.output_dir = resolve(base, yaml_path(out["dir"], "output.dir"));
        if (out["empty_result"]) {
            const std::string v = yaml_scalar<std::string>(
                out["empty_result"], "output.empty_result", "error or reason");
            if (v != "error" && v != "reason")
                throw InputError(yaml_subject(out["empty_result"], "output.empty_result"),
                                 "'" + v + "' must be error or reason");
            c.empty_result_is_reason = v == "reason";
        }
    } else {
        c.output_dir = resolve(base, "out");
    }
    c.resolved["source"] = YAML::Clone(c.source);
    c.resolved["stages"] = resolved_stages;
    c.resolved["grasp"] = resolved_grasp(c.grasp);
    if (c.hand) c.resolved["hand"] = resolved_hand(*c.hand);
    c.resolved["output"]["dir"] = c.output_dir;
    c.resolved["output"]["empty_result"] = c.empty_result_is_reason ? "reason" : "error";
    return c;
}

/// build, with every error naming the config file: "<config>: line 3: voxel_downsample: ...".
PipelineConfig build_named(const YAML::Node& root, const std::string& subject,
                           const std::string& base, const std::vector<std::string>& overrides) {
    try {
        std::size_t nodes = 0;
        check_node_count(root, nodes, subject);
        return build(root, subject, base, overrides);
    } catch (const InputError& e) {
        if (e.subject() == subject) throw;
        throw InputError(subject, e.subject() + ": " + e.message());
    } catch (const YAML::Exception& e) {
        // A yaml-cpp error that no typed read (pipeline/yaml_access) turned into an InputError.
        const std::string line =
            e.mark.line >= 0 ? "line " + std::to_string(e.mark.line + 1) + ": " : "";
        throw InputError(subject, line + (e.msg == "bad conversion"
                                              ? "a value of the wrong kind (a list or map where a "
                                                "name or number belongs)"
                                              : e.msg));
    }
}

}  // namespace

std::uint32_t source_fields(const YAML::Node& source) {
    const std::string type =
        source["type"] ? yaml_scalar<std::string>(source["type"], "source.type", kSourceTypes) : "";
    if (type == "mesh" || type == "torus") return kFieldNormals | kFieldInwardNormals;
    if ((type == "pcd" || type == "ply") && source_is_mesh(source))  // a PLY with faces
        return kFieldNormals | kFieldInwardNormals;
    if (type == "depth") return kFieldSensors | kFieldSensorAxes;
    if (type == "pcd" || type == "ply") {
        std::uint32_t f = 0;
        std::vector<std::string> paths;
        if (source["path"]) paths.push_back(yaml_path(source["path"], "source.path"));
        bool all_posed = source["scans"] && source["scans"].IsSequence();
        if (source["scans"] && source["scans"].IsSequence())
            for (std::size_t i = 0; i < source["scans"].size(); ++i) {
                const YAML::Node s = source["scans"][i];
                const std::string where = "source.scans[" + std::to_string(i) + "]";
                yaml_require_map(s, where, "a scan {path: scan.pcd, pose: [...]}");
                if (s["path"]) paths.push_back(yaml_path(s["path"], where + ".path"));
                all_posed = all_posed && s["pose"];
            }
        if (source["conf"]) all_posed = true;
        bool normals = !paths.empty(), viewpoint = !paths.empty();
        for (const auto& p : paths) {
            const ScanHeader h = read_scan_header(p);
            normals = normals && h.normals;
            viewpoint = viewpoint && h.viewpoint;
        }
        if (normals) f |= kFieldNormals;
        if (normals && source["normals"] &&
            yaml_scalar<std::string>(source["normals"], "source.normals", "inward or unoriented") ==
                "inward")
            f |= kFieldInwardNormals;
        if (all_posed || viewpoint || (source["pose"] && source["path"]) || source["viewpoint"])
            f |= kFieldSensors;
        return f;
    }
    throw InputError("source.type", "'" + type +
                                        "' is not a source; use pcd, ply, mesh, depth "
                                        "or torus");
}

PlanParams parse_grasp_params(const YAML::Node& grasp) {
    return at_grasp_key(grasp, [&] { return parse_grasp(grasp); });
}

YAML::Node resolved_grasp_params(const PlanParams& params) { return resolved_grasp(params); }

PipelineConfig load_pipeline_config(const std::string& path,
                                    const std::vector<std::string>& overrides) {
    if (!fs::is_regular_file(path)) throw InputError(path, "cannot open the config file");
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::Exception& e) {
        throw InputError(path, "line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
    const std::string base = fs::absolute(path).parent_path().string();
    PipelineConfig c = build_named(root, path, base, overrides);
    c.path = path;
    return c;
}

PipelineConfig parse_pipeline_config(const std::string& yaml_text, const std::string& base_dir,
                                     const std::vector<std::string>& overrides,
                                     const std::string& subject) {
    YAML::Node root;
    try {
        root = YAML::Load(yaml_text);
    } catch (const YAML::Exception& e) {
        throw InputError(subject, "line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
    }
    return build_named(root, subject, base_dir, overrides);
}

hand::HandSpec hand_spec(const std::string& value, const std::string& base,
                         const std::string& subject) {
    if (const auto shipped = hand::shipped_hand(value)) return *shipped;
    const std::string path = resolve(base, value);
    std::error_code ec;
    if (value.empty() || !std::filesystem::is_regular_file(path, ec))
        throw InputError(subject, "'" + value + "' is neither a shipped hand (" + shipped_names() +
                                      ") nor a URDF file");
    hand::HandSpec spec;
    spec.urdf = path;
    spec.name = std::filesystem::path(path).stem().string();
    return spec;
}

void set_hand(PipelineConfig& config, const hand::HandSpec& spec) {
    config.hand = spec;
    config.resolved["hand"] = resolved_hand(spec);
}

std::size_t drop_stage(PipelineConfig& config, const std::string& name) {
    const std::size_t before = config.stages.size();
    config.stages.erase(std::remove_if(config.stages.begin(), config.stages.end(),
                                       [&](const auto& stage) { return stage->name() == name; }),
                        config.stages.end());
    if (config.resolved["stages"] && config.resolved["stages"].IsSequence()) {
        YAML::Node kept(YAML::NodeType::Sequence);
        for (const YAML::Node& entry : config.resolved["stages"])
            if (!(entry.IsMap() && entry[name])) kept.push_back(entry);
        config.resolved["stages"] = kept;
    }
    return before - config.stages.size();
}

}  // namespace fcgrasp
