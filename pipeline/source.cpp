#include "pipeline/source.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/ply.hpp"
#include "io/text_lines.hpp"
#include "pipeline/sources/depth.hpp"
#include "pipeline/sources/pose.hpp"
#include "pipeline/sources/scan.hpp"
#include "pipeline/sources/torus.hpp"
#include "pipeline/yaml_access.hpp"

namespace fcgrasp {
namespace {

constexpr const char* kPoseKinds = "a pose (7 numbers x y z qx qy qz qw, or 16 of a 4x4 matrix)";
constexpr const char* kIntrinsicsKinds = "a path (string) or a map {fx, fy, cx, cy}";
constexpr const char* kNormalsKinds = "inward or unoriented";
constexpr const char* kScansKinds = "a list of scans [{path: scan.pcd, pose: [...]}, ...]";
constexpr const char* kScanKinds = "a scan {path: scan.pcd, pose: [...]}";
constexpr const char* kFramesKinds = "a list of frames [{depth: d.png, pose: [...]}, ...]";
constexpr const char* kFrameKinds = "a frame {depth: d.png, mask: m.png, pose: [...]}";

void check_keys(const YAML::Node& node, const std::string& where, std::set<std::string> known) {
    known.insert("type");
    for (const auto& kv : node) {
        const std::string key = yaml_key(kv.first, where);
        if (!known.count(key)) {
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            throw InputError(where + "." + key, "unknown key; known keys: " + list);
        }
    }
}

double units_scale(const YAML::Node& source) {
    if (!source["units"]) return 1.0;
    const std::string u = yaml_scalar<std::string>(source["units"], "source.units", "m or mm");
    if (u == "m") return 1.0;
    if (u == "mm") return 0.001;
    throw InputError("source.units", "'" + u + "' must be m or mm");
}

Eigen::Isometry3d pose_of(const YAML::Node& node, const std::string& where) {
    return parse_pose(yaml_numbers(node, where, kPoseKinds), where);
}

Cloud from_surface_points(const SurfacePoints& p) {
    Cloud c;
    c.positions = to_float(p.positions);
    c.normals = to_float(p.normals);
    c.normals_inward = true;
    return c;
}

bool is_ply_path(const std::string& path) { return text::lower_extension(path) == ".ply"; }

bool is_ply_mesh(const std::string& path) { return is_ply_path(path) && ply_face_count(path) > 0; }

SourceResult mesh(const YAML::Node& s, double scale, const std::string& type) {
    for (const auto& kv : s) {
        const std::string key = yaml_key(kv.first, "source");
        if (key != "type" && key != "path" && key != "count" && key != "seed" && key != "units") {
            throw InputError("source." + key,
                             type == "mesh"
                                 ? "unknown key; known keys: count, path, seed, type, units"
                                 : "unknown key for a PLY with faces, which is read as a mesh; "
                                   "known keys: count, path, seed, type, units");
        }
    }
    if (!s["path"]) throw InputError("source.path", "missing: the mesh file");
    const std::string path = yaml_path(s["path"], "source.path");
    const TriangleMesh triangles = load_mesh(path, scale);
    MeshSampleParams p;
    if (s["count"]) p.count = yaml_scalar<int>(s["count"], "source.count", "an integer");
    if (s["seed"]) p.seed = yaml_scalar<std::uint64_t>(s["seed"], "source.seed", "an integer >= 0");
    const MeshSample sample = sample_mesh(triangles, p);
    SourceResult r;
    r.cloud = from_surface_points(sample.points);
    r.dropped_degenerate_faces = sample.dropped_faces;
    r.mesh = std::make_shared<const TriangleMesh>(triangles);
    if (sample.points.size() == 0) {
        r.empty_reason = "all " + std::to_string(triangles.faces.size()) + " faces of " + path +
                         " have zero area";
    }
    return r;
}

/// Throws InputError(path, ...) unless the mask has the depth image's size.
void check_mask_size(const std::string& path, const LabelImage& mask, const DepthImage& image) {
    if (mask.width != image.width || mask.height != image.height)
        throw InputError(path,
                         "is " + std::to_string(mask.width) + " x " + std::to_string(mask.height) +
                             "; the object mask must have "
                             "the depth image's size, " +
                             std::to_string(image.width) + " x " + std::to_string(image.height));
}

SourceResult scans(const YAML::Node& s, double scale) {
    check_keys(s, "source",
               {"path", "pose", "scans", "conf", "units", "normals", "viewpoint", "object_mask"});
    std::optional<Eigen::Vector3d> viewpoint;
    if (s["viewpoint"]) {
        const std::vector<double> v = yaml_numbers(s["viewpoint"], "source.viewpoint", "[x, y, z]");
        if (v.size() != 3)
            throw InputError("source.viewpoint",
                             "expected [x, y, z] (the sensor's position in "
                             "the scan's frame), got " +
                                 std::to_string(v.size()) + " numbers");
        viewpoint = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    std::vector<std::pair<std::string, std::optional<Eigen::Isometry3d>>> inputs;
    if (s["path"]) {
        std::optional<Eigen::Isometry3d> pose;
        if (s["pose"]) pose = pose_of(s["pose"], "source.pose");
        inputs.emplace_back(yaml_path(s["path"], "source.path"), pose);
    }
    if (s["scans"]) {
        yaml_require_list(s["scans"], "source.scans", kScansKinds);
        for (std::size_t i = 0; i < s["scans"].size(); ++i) {
            const YAML::Node item = s["scans"][i];
            const std::string where = "source.scans[" + std::to_string(i) + "]";
            yaml_require_map(item, where, kScanKinds);
            if (!item["path"]) throw InputError(where, "needs a path");
            std::optional<Eigen::Isometry3d> pose;
            if (item["pose"]) pose = pose_of(item["pose"], where + ".pose");
            inputs.emplace_back(yaml_path(item["path"], where + ".path"), pose);
        }
    }
    if (s["conf"]) {
        for (const NamedPose& np : read_bunny_conf(yaml_path(s["conf"], "source.conf")))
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
        params.viewpoint = viewpoint;
        Scan scan = load_scan(path, params);
        // One organised frame is a camera image: its pixels let stages reason as for a depth
        // image (free space, objects' pixels, picks by pixel).
        if (inputs.size() == 1) {
            DepthImage image;
            if (fit_organised_camera(scan, &image)) r.depth_images.push_back(std::move(image));
        }
        r.dropped_non_finite += scan.dropped_non_finite;
        r.holes += scan.holes;
        clouds.push_back(std::move(scan.cloud));
    }
    const std::string normals =
        s["normals"] ? yaml_scalar<std::string>(s["normals"], "source.normals", kNormalsKinds) : "";
    const bool inward = normals == "inward";
    if (s["normals"] && !inward && normals != "unoriented")
        throw InputError("source.normals", "'" + normals + "' must be inward or unoriented");
    r.cloud = clouds.size() == 1 ? std::move(clouds.front()) : fuse_scans(clouds);
    if (s["object_mask"]) {
        const std::string mask = yaml_path(s["object_mask"], "source.object_mask");
        if (r.depth_images.empty())
            throw InputError(mask,
                             "an object mask needs the pixels of one camera frame: a depth "
                             "image or an organised PCD (this scan has none)");
        r.object_mask = read_label_image(mask);
        check_mask_size(mask, *r.object_mask, r.depth_images.front());
    }
    if (r.cloud.has_normals()) r.cloud.normals_inward = inward;
    return r;
}

SourceResult depth(const YAML::Node& s, double scale_units, const SourceOptions& options) {
    check_keys(s, "source",
               {"depth", "mask", "object_mask", "pose", "frames", "trajectory", "intrinsics",
                "depth_scale", "units"});
    if (!s["intrinsics"])
        throw InputError("source.intrinsics",
                         "missing: give {fx, fy, cx, cy} or a CameraInfo YAML / JSON file");
    Intrinsics k;
    std::optional<double> file_depth_scale;
    if (s["intrinsics"].IsScalar()) {
        const IntrinsicsFile file =
            read_intrinsics_file(yaml_path(s["intrinsics"], "source.intrinsics"));
        k = file.intrinsics;
        file_depth_scale = file.depth_scale_m;
    } else {
        yaml_require_map(s["intrinsics"], "source.intrinsics", kIntrinsicsKinds);
        for (const char* key : {"fx", "fy", "cx", "cy"})
            if (!s["intrinsics"][key])
                throw InputError(std::string("source.intrinsics.") + key, "missing");
        k.fx = yaml_scalar<double>(s["intrinsics"]["fx"], "source.intrinsics.fx", "a number");
        k.fy = yaml_scalar<double>(s["intrinsics"]["fy"], "source.intrinsics.fy", "a number");
        k.cx = yaml_scalar<double>(s["intrinsics"]["cx"], "source.intrinsics.cx", "a number");
        k.cy = yaml_scalar<double>(s["intrinsics"]["cy"], "source.intrinsics.cy", "a number");
        k.validate();
    }
    // The config's depth_scale wins, then the intrinsics file's, then millimetres.
    double depth_scale =
        s["depth_scale"] ? yaml_scalar<double>(s["depth_scale"], "source.depth_scale", "a number")
                         : file_depth_scale.value_or(0.001);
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
        if (s["mask"]) mask = yaml_path(s["mask"], "source.mask");
        r.depth_images.emplace_back();
        r.cloud = depth_to_cloud(yaml_path(s["depth"], "source.depth"), k, depth_scale, mask, pose,
                                 cut ? &*cut : nullptr, &r.depth_images.back(), &r.holes);
        if (s["object_mask"]) {
            const std::string object_mask = yaml_path(s["object_mask"], "source.object_mask");
            r.object_mask = read_label_image(object_mask);
            check_mask_size(object_mask, *r.object_mask, r.depth_images.back());
        }
        return finish();
    }
    if (!s["frames"])
        throw InputError("source", "a depth source needs `depth:` or `frames: [...]`");
    yaml_require_list(s["frames"], "source.frames", kFramesKinds);
    std::vector<TimedPose> trajectory;
    if (s["trajectory"]) {
        trajectory = read_tum_trajectory(yaml_path(s["trajectory"], "source.trajectory"));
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
        yaml_require_map(f, where, kFrameKinds);
        if (!f["depth"]) throw InputError(where, "needs depth: <image>");
        DepthFrame frame;
        frame.depth_path = yaml_path(f["depth"], where + ".depth");
        if (f["mask"]) frame.mask_path = yaml_path(f["mask"], where + ".mask");
        if (f["pose"])
            frame.T_world_camera = pose_of(f["pose"], where + ".pose");
        else if (!trajectory.empty())
            frame.T_world_camera = trajectory[i].T_world_sensor;
        else
            throw InputError(where, "needs a pose (or give source.trajectory)");
        frames.push_back(frame);
    }
    r.cloud =
        fuse_depth_frames(frames, k, depth_scale, cut ? &*cut : nullptr, &r.depth_images, &r.holes);
    return finish();
}

}  // namespace

bool source_is_mesh(const YAML::Node& source) {
    const std::string type =
        source["type"] ? yaml_scalar<std::string>(source["type"], "source.type", kSourceTypes) : "";
    if (type == "mesh") return true;
    if (type != "pcd" && type != "ply") return false;
    if (!source["path"] || !source["path"].IsScalar()) return false;
    return is_ply_mesh(source["path"].Scalar());
}

void check_source_values(const YAML::Node& source) {
    yaml_require_map(source, "source", "a map like {type: pcd, path: scan.pcd}");
    for (const auto& kv : source) {
        const std::string key = yaml_key(kv.first, "source");
        const std::string where = "source." + key;
        const YAML::Node& v = kv.second;
        if (key == "type") {
            yaml_scalar<std::string>(v, where, kSourceTypes);
        } else if (key == "path" || key == "depth" || key == "mask" || key == "object_mask" ||
                   key == "trajectory" || key == "conf") {
            yaml_path(v, where);
        } else if (key == "units") {
            yaml_scalar<std::string>(v, where, "m or mm");
        } else if (key == "normals") {
            yaml_scalar<std::string>(v, where, kNormalsKinds);
        } else if (key == "pose") {
            yaml_numbers(v, where, kPoseKinds);
        } else if (key == "viewpoint") {
            yaml_numbers(v, where, "[x, y, z]");
        } else if (key == "count") {
            yaml_scalar<int>(v, where, "an integer");
        } else if (key == "seed") {
            yaml_scalar<std::uint64_t>(v, where, "an integer >= 0");
        } else if (key == "major_radius" || key == "minor_radius" || key == "depth_scale") {
            yaml_scalar<double>(v, where, "a number");
        } else if (key == "intrinsics") {
            if (v.IsScalar()) {
                yaml_path(v, where);
            } else {
                yaml_require_map(v, where, kIntrinsicsKinds);
                for (const auto& item : v) yaml_key(item.first, where);
            }
        } else if (key == "scans" || key == "frames") {
            yaml_require_list(v, where, key == "scans" ? kScansKinds : kFramesKinds);
            for (std::size_t i = 0; i < v.size(); ++i) {
                const YAML::Node item = v[i];
                const std::string at = where + "[" + std::to_string(i) + "]";
                yaml_require_map(item, at, key == "scans" ? kScanKinds : kFrameKinds);
                for (const auto& field : item) {
                    const std::string name = yaml_key(field.first, at);
                    if (name == "path" || name == "depth" || name == "mask")
                        yaml_path(field.second, at + "." + name);
                    else if (name == "pose")
                        yaml_numbers(field.second, at + "." + name, kPoseKinds);
                }
            }
        }
    }
}

SourceResult load_source(const YAML::Node& source, const SourceOptions& options) {
    const std::string type = yaml_scalar<std::string>(source["type"], "source.type", kSourceTypes);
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
            p.major_radius_m = scale * yaml_scalar<double>(source["major_radius"],
                                                           "source.major_radius", "a number");
        if (source["minor_radius"])
            p.minor_radius_m = scale * yaml_scalar<double>(source["minor_radius"],
                                                           "source.minor_radius", "a number");
        if (source["count"])
            p.count = yaml_scalar<int>(source["count"], "source.count", "an integer");
        if (source["seed"])
            p.seed = yaml_scalar<std::uint64_t>(source["seed"], "source.seed", "an integer >= 0");
        SourceResult r;
        r.cloud = from_surface_points(sample_torus(p));
        return r;
    }
    throw InputError("source.type",
                     "'" + type + "' is not a source; use pcd, ply, mesh, depth or torus");
}

}  // namespace fcgrasp
