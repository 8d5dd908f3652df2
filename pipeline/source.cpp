#include "pipeline/source.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "filters/mesh.hpp"
#include "grasp/error.hpp"
#include "pipeline/sources/depth.hpp"
#include "pipeline/sources/pose.hpp"
#include "pipeline/sources/scan.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

/// Reads a typed value of the source map; `where` names it in errors (e.g. "source.count").
template <class T>
T value(const YAML::Node& node, const std::string& where, const char* expected) {
    try {
        return node.as<T>();
    } catch (const YAML::Exception&) {
        throw InputError(where, std::string("expected ") + expected);
    }
}

void check_keys(const YAML::Node& node, const std::string& where, std::set<std::string> known) {
    known.insert("type");
    for (const auto& kv : node) {
        const std::string key = kv.first.as<std::string>();
        if (!known.count(key)) {
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            throw InputError(where + "." + key, "unknown key; known keys: " + list);
        }
    }
}

double units_scale(const YAML::Node& source) {
    if (!source["units"]) return 1.0;
    const std::string u = value<std::string>(source["units"], "source.units", "m or mm");
    if (u == "m") return 1.0;
    if (u == "mm") return 0.001;
    throw InputError("source.units", "'" + u + "' must be m or mm");
}

Eigen::Isometry3d pose_of(const YAML::Node& node, const std::string& where) {
    return parse_pose(value<std::vector<double>>(node, where, "7 or 16 numbers"), where);
}

Cloud from_surface_points(const SurfacePoints& p) {
    Cloud c;
    c.positions = to_float(p.positions);
    c.normals = to_float(p.normals);
    c.normals_inward = true;
    return c;
}

bool is_ply_path(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext == ".ply";
}

bool is_ply_mesh(const std::string& path) { return is_ply_path(path) && ply_face_count(path) > 0; }

SourceResult mesh(const YAML::Node& s, double scale, const std::string& type) {
    for (const auto& kv : s) {
        const std::string key = kv.first.as<std::string>();
        if (key != "type" && key != "path" && key != "count" && key != "seed" && key != "units") {
            throw InputError("source." + key,
                             type == "mesh"
                                 ? "unknown key; known keys: count, path, seed, type, units"
                                 : "unknown key for a PLY with faces, which is read as a mesh; "
                                   "known keys: count, path, seed, type, units");
        }
    }
    if (!s["path"]) throw InputError("source.path", "missing: the mesh file");
    const TriangleMesh triangles = load_mesh(s["path"].as<std::string>(), scale);
    MeshSampleParams p;
    if (s["count"]) p.count = value<int>(s["count"], "source.count", "an integer");
    if (s["seed"]) p.seed = value<std::uint64_t>(s["seed"], "source.seed", "an integer");
    const MeshSample sample = sample_mesh(triangles, p);
    SourceResult r;
    r.cloud = from_surface_points(sample.points);
    r.dropped_degenerate_faces = sample.dropped_faces;
    if (sample.points.size() == 0) {
        r.empty_reason = "all " + std::to_string(triangles.faces.size()) + " faces of " +
                         s["path"].as<std::string>() + " have zero area";
    }
    return r;
}

SourceResult scans(const YAML::Node& s, double scale) {
    check_keys(s, "source", {"path", "pose", "scans", "conf", "units", "normals"});
    std::vector<std::pair<std::string, std::optional<Eigen::Isometry3d>>> inputs;
    if (s["path"]) {
        std::optional<Eigen::Isometry3d> pose;
        if (s["pose"]) pose = pose_of(s["pose"], "source.pose");
        inputs.emplace_back(value<std::string>(s["path"], "source.path", "a path"), pose);
    }
    if (s["scans"]) {
        if (!s["scans"].IsSequence()) throw InputError("source.scans", "must be a list");
        for (std::size_t i = 0; i < s["scans"].size(); ++i) {
            const YAML::Node item = s["scans"][i];
            const std::string where = "source.scans[" + std::to_string(i) + "]";
            if (!item["path"]) throw InputError(where, "needs a path");
            std::optional<Eigen::Isometry3d> pose;
            if (item["pose"]) pose = pose_of(item["pose"], where + ".pose");
            inputs.emplace_back(value<std::string>(item["path"], where + ".path", "a path"), pose);
        }
    }
    if (s["conf"]) {
        for (const NamedPose& np :
             read_bunny_conf(value<std::string>(s["conf"], "source.conf", "a path")))
            inputs.emplace_back(np.path, np.T_world_scan);
    }
    if (inputs.empty()) throw InputError("source", "give path, scans or conf");
    for (const auto& input : inputs) {
        if (is_ply_mesh(input.first)) {
            throw InputError(input.first,
                             "is a PLY with faces (a mesh) among several scans; give it alone as "
                             "source: {type: ply, path: ...}, or give point sets only");
        }
    }
    SourceResult r;
    std::vector<Cloud> clouds;
    for (const auto& [path, pose] : inputs) {
        ScanParams params;
        params.scale = scale;
        params.T_world_scan = pose;
        Scan scan = load_scan(path, params);
        r.dropped_non_finite += scan.dropped_non_finite;
        r.holes += scan.holes;
        clouds.push_back(std::move(scan.cloud));
    }
    const bool inward = s["normals"] && s["normals"].as<std::string>() == "inward";
    if (s["normals"] && !inward && s["normals"].as<std::string>() != "unoriented")
        throw InputError("source.normals", "must be inward or unoriented");
    r.cloud = clouds.size() == 1 ? std::move(clouds.front()) : fuse_scans(clouds);
    if (r.cloud.has_normals()) r.cloud.normals_inward = inward;
    return r;
}

SourceResult depth(const YAML::Node& s, double scale_units, const SourceOptions& options) {
    check_keys(
        s, "source",
        {"depth", "mask", "pose", "frames", "trajectory", "intrinsics", "depth_scale", "units"});
    if (!s["intrinsics"])
        throw InputError("source.intrinsics",
                         "missing: give {fx, fy, cx, cy} or a CameraInfo YAML / JSON file");
    Intrinsics k;
    if (s["intrinsics"].IsScalar()) {
        k = read_intrinsics(s["intrinsics"].as<std::string>());
    } else {
        for (const char* key : {"fx", "fy", "cx", "cy"})
            if (!s["intrinsics"][key])
                throw InputError(std::string("source.intrinsics.") + key, "missing");
        k.fx = value<double>(s["intrinsics"]["fx"], "source.intrinsics.fx", "a number");
        k.fy = value<double>(s["intrinsics"]["fy"], "source.intrinsics.fy", "a number");
        k.cx = value<double>(s["intrinsics"]["cx"], "source.intrinsics.cx", "a number");
        k.cy = value<double>(s["intrinsics"]["cy"], "source.intrinsics.cy", "a number");
        k.validate();
    }
    double depth_scale = s["depth_scale"]
                             ? value<double>(s["depth_scale"], "source.depth_scale", "a number")
                             : 0.001;
    depth_scale *= scale_units;
    SourceResult r;
    std::optional<DepthCut> cut;
    if (options.depth_range_m) {
        cut.emplace();
        cut->min_m = options.depth_range_m->first;
        cut->max_m = options.depth_range_m->second;
    }
    const auto finish = [&]() {
        if (cut) r.depth_range_dropped = std::make_pair(cut->near, cut->far);
        return r;
    };
    if (s["depth"]) {
        std::optional<Eigen::Isometry3d> pose;
        if (s["pose"]) pose = pose_of(s["pose"], "source.pose");
        std::optional<std::string> mask;
        if (s["mask"]) mask = s["mask"].as<std::string>();
        r.depth_images.emplace_back();
        r.cloud = depth_to_cloud(s["depth"].as<std::string>(), k, depth_scale, mask, pose,
                                 cut ? &*cut : nullptr, &r.depth_images.back(), &r.holes);
        return finish();
    }
    if (!s["frames"] || !s["frames"].IsSequence())
        throw InputError("source", "a depth source needs `depth:` or `frames: [...]`");
    std::vector<TimedPose> trajectory;
    if (s["trajectory"]) {
        trajectory = read_tum_trajectory(s["trajectory"].as<std::string>());
        if (trajectory.size() != s["frames"].size())
            throw InputError("source.trajectory", std::to_string(trajectory.size()) +
                                                      " poses for " +
                                                      std::to_string(s["frames"].size()) +
                                                      " frames; give one pose per frame, in order");
    }
    std::vector<DepthFrame> frames;
    for (std::size_t i = 0; i < s["frames"].size(); ++i) {
        const YAML::Node f = s["frames"][i];
        const std::string where = "source.frames[" + std::to_string(i) + "]";
        if (!f["depth"]) throw InputError(where, "needs depth: <image>");
        DepthFrame frame;
        frame.depth_path = f["depth"].as<std::string>();
        if (f["mask"]) frame.mask_path = f["mask"].as<std::string>();
        if (f["pose"])
            frame.T_world_camera = pose_of(f["pose"], where + ".pose");
        else if (!trajectory.empty())
            frame.T_world_camera = trajectory[i].T_world_sensor;
        else
            throw InputError(where, "needs a pose (or give source.trajectory)");
        frames.push_back(frame);
    }
    r.cloud = fuse_depth_frames(frames, k, depth_scale, cut ? &*cut : nullptr, &r.depth_images,
                                &r.holes);
    return finish();
}

}  // namespace

bool source_is_mesh(const YAML::Node& source) {
    const std::string type = source["type"] ? source["type"].as<std::string>() : "";
    if (type == "mesh") return true;
    if (type != "pcd" && type != "ply") return false;
    if (!source["path"] || !source["path"].IsScalar()) return false;
    return is_ply_mesh(source["path"].as<std::string>());
}

SourceResult load_source(const YAML::Node& source, const SourceOptions& options) {
    const std::string type = value<std::string>(source["type"], "source.type", "a string");
    const double scale = units_scale(source);
    if (type == "pcd" || type == "ply") {
        if (source_is_mesh(source)) return mesh(source, scale, type);
        return scans(source, scale);
    }
    if (type == "depth") return depth(source, scale, options);
    if (type == "mesh") return mesh(source, scale, type);
    if (type == "torus") {
        check_keys(source, "source", {"major_radius", "minor_radius", "count", "seed", "units"});
        TorusParams p;
        if (source["major_radius"])
            p.major_radius_m =
                scale * value<double>(source["major_radius"], "source.major_radius", "a number");
        if (source["minor_radius"])
            p.minor_radius_m =
                scale * value<double>(source["minor_radius"], "source.minor_radius", "a number");
        if (source["count"]) p.count = value<int>(source["count"], "source.count", "an integer");
        if (source["seed"])
            p.seed = value<std::uint64_t>(source["seed"], "source.seed", "an integer");
        SourceResult r;
        r.cloud = from_surface_points(sample_torus(p));
        return r;
    }
    throw InputError("source.type",
                     "'" + type + "' is not a source; use pcd, ply, mesh, depth or torus");
}

}  // namespace fcgrasp
