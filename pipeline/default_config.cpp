#include "pipeline/default_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "geometry/knn_tree.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/text_lines.hpp"
#include "pipeline/source.hpp"
#include "pipeline/sources/depth.hpp"
#include "pipeline/sources/scan.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

/// Whether a PLY header declares faces (`element face N`, N > 0).
bool ply_has_faces(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot open the file");
    std::string line;
    for (int i = 0; i < 200 && std::getline(in, line); ++i) {
        std::istringstream words(line);
        std::string a, b;
        long long n = 0;
        if (words >> a >> b >> n && a == "element" && b == "face") return n > 0;
        if (line.rfind("end_header", 0) == 0) break;
    }
    return false;
}

template <class V>
double diagonal(const std::vector<V>& points) {
    if (points.empty()) return 0.0;
    V lo = points[0], hi = lo;
    for (const auto& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return static_cast<double>((hi - lo).norm());
}

/// The `units` to write: the option, or "mm" when the file's bounding box (read as metres) is
/// larger than any object a hand grasps.
std::string choose_units(const std::string& option, double diagonal_as_metres, std::string& note) {
    if (!option.empty()) {
        if (option != "m" && option != "mm")
            throw InputError("--units", "'" + option + "' must be m or mm");
        return option;
    }
    if (diagonal_as_metres > 5.0) {
        note += "; its bounding box is " + std::to_string(diagonal_as_metres) +
                " units across, so it is read as millimetres (give --units m to override)";
        return "mm";
    }
    return "m";
}

/// The share of `points` that are visible from `viewpoint`: each is the nearest in its bin of a
/// cube-map z-buffer around the viewpoint, to a tolerance (the depth-image view of the scan). A
/// single view is visible all over; a scan of an object from all sides hides about half of its
/// points behind the other half.
double fraction_visible(const std::vector<Eigen::Vector3f>& points,
                        const Eigen::Vector3d& viewpoint) {
    if (points.size() < 10) return 1.0;
    // Angular spacing of the points seen from the viewpoint: median neighbour distance over range.
    const KnnTree tree(points);
    std::vector<double> spacing, range;
    std::vector<KnnTree::Neighbour> nn;
    const std::size_t stride = std::max<std::size_t>(1, points.size() / 2000);
    for (std::size_t i = 0; i < points.size(); i += stride) {
        tree.nearest_sorted(points[i], 2, nn);
        if (nn.size() == 2) spacing.push_back(std::sqrt(static_cast<double>(nn[1].first)));
        range.push_back((points[i].cast<double>() - viewpoint).norm());
    }
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    std::nth_element(range.begin(), range.begin() + range.size() / 2, range.end());
    const double gap = spacing[spacing.size() / 2], median_range = range[range.size() / 2];
    if (!(gap > 0.0) || !(median_range > 0.0)) return 1.0;
    const double bin = 3.0 * gap / median_range;  // radians, a few points per bin
    const auto key_of = [&](const Eigen::Vector3d& d) {
        int axis = 0;
        d.cwiseAbs().maxCoeff(&axis);
        const int face = 2 * axis + (d[axis] < 0.0 ? 1 : 0);
        const double u = d[(axis + 1) % 3] / std::abs(d[axis]);
        const double v = d[(axis + 2) % 3] / std::abs(d[axis]);
        const auto iu = static_cast<std::int64_t>(std::floor(std::atan(u) / bin));
        const auto iv = static_cast<std::int64_t>(std::floor(std::atan(v) / bin));
        return (static_cast<std::uint64_t>(face) << 60) ^
               (static_cast<std::uint64_t>(iu + (1 << 28)) << 30) ^
               static_cast<std::uint64_t>(iv + (1 << 28));
    };
    std::unordered_map<std::uint64_t, double> nearest;
    std::vector<std::uint64_t> keys(points.size());
    std::vector<double> ranges(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d d = points[i].cast<double>() - viewpoint;
        ranges[i] = d.norm();
        if (!(ranges[i] > 0.0)) continue;
        keys[i] = key_of(d);
        auto [it, added] = nearest.emplace(keys[i], ranges[i]);
        if (!added) it->second = std::min(it->second, ranges[i]);
    }
    std::size_t visible = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!(ranges[i] > 0.0)) continue;
        const double tolerance = std::max(5.0 * gap, 0.02 * ranges[i]);
        if (ranges[i] <= nearest[keys[i]] + tolerance) ++visible;
    }
    return static_cast<double>(visible) / static_cast<double>(points.size());
}

std::string number(double v) {
    std::ostringstream s;
    s.precision(4);
    s << v;
    return s.str();
}

}  // namespace

DefaultPipeline default_pipeline(const std::string& scan_path,
                                 const DefaultPipelineOptions& options) {
    if (!fs::exists(scan_path)) throw InputError(scan_path, "no such file");
    if (options.count < 4)
        throw InputError("--count", "= " + std::to_string(options.count) + " must be >= 4");
    const std::string ext = text::lower_extension(scan_path);
    const std::string path = fs::absolute(scan_path).lexically_normal().string();
    const std::string out = options.output_dir.empty()
                                ? "out/" + fs::path(scan_path).stem().string()
                                : options.output_dir;
    YAML::Emitter quoted;
    quoted << YAML::DoubleQuoted << path;
    const std::string qpath = quoted.c_str();
    std::ostringstream y;
    DefaultPipeline d;
    const std::string grasp =
        "grasp: { half_angle_deg: 10, depth: 4, subdivision: 10, samples_per_cell: 8, "
        "output_grasps: 100 }\n";

    const bool mesh = ext == ".obj" || ext == ".stl" || (ext == ".ply" && ply_has_faces(scan_path));
    if (mesh) {
        d.kind = "mesh";
        d.note = "a mesh: sampled by area to " + std::to_string(options.count) +
                 " points with inward normals from its faces";
        const double diag = diagonal(load_mesh(scan_path).vertices);
        const std::string units = choose_units(options.units, diag, d.note);
        y << "# Default pipeline for a mesh (fcgrasp run "
          << fs::path(scan_path).filename().string() << ").\nsource: { type: mesh, path: " << qpath
          << ", units: " << units << ", count: " << options.count << ", seed: 1 }\n";
    } else if (ext == ".pcd" || ext == ".ply") {
        YAML::Node src;
        src["type"] = ext == ".pcd" ? "pcd" : "ply";
        src["path"] = path;
        const ScanHeader header = read_scan_header(path);
        const Cloud cloud = load_source(src).cloud;  // finite points only
        const double diag_file = diagonal(cloud.positions);
        if (cloud.empty()) throw InputError(scan_path, "has no point with finite coordinates");
        std::string units_note;
        const std::string units = choose_units(options.units, diag_file, units_note);
        const double diag = units == "mm" ? diag_file * 0.001 : diag_file;
        if (!(diag > 0.0)) throw InputError(scan_path, "all points are at one place");
        // One view or many: an organised scan is one camera frame; otherwise look from the
        // scan's VIEWPOINT (the origin when it has none).
        const Eigen::Vector3d viewpoint =
            cloud.has_sensors() ? cloud.sensors[0].origin() : Eigen::Vector3d::Zero();
        std::string why;
        if (header.height > 1) {
            why = "organised " + std::to_string(header.width) + " x " +
                  std::to_string(header.height) + ": one camera frame";
        } else {
            const double visible = fraction_visible(cloud.positions, viewpoint);
            if (visible >= 0.9)
                why = number(100.0 * visible) + "% of its points are visible from " +
                      (cloud.has_sensors() ? "its VIEWPOINT" : "the origin, its sensor");
        }
        if (!why.empty()) {
            d.kind = "single view";
            d.note = "a single view (" + why +
                     "): treated like a depth image: up to 3 m from the sensor, table removed, "
                     "the objects on it found and grasped one by one, normals oriented away from "
                     "the sensor" +
                     std::string(options.complete ? ", the unseen side completed by symmetry"
                                                  : " (--no-complete: not completed)") +
                     units_note;
            y << "# Default pipeline for a single-view scan (fcgrasp run "
              << fs::path(scan_path).filename().string() << "): " << why << ".\n"
              << "source: { type: " << (ext == ".pcd" ? "pcd" : "ply") << ", path: " << qpath
              << ", units: " << units << (cloud.has_sensors() ? "" : ", viewpoint: [0, 0, 0]")
              << " }\nstages:\n"
              << "  - depth_range: { min: 0.0, max: 3.0 }\n"
              << "  - remove_plane: { distance: 0.01 }\n"
              << "  - voxel_downsample: { leaf_size: 0.004 }\n"
              << "  - segment_objects: {}\n"
              << "  - estimate_normals: { k: 20 }\n"
              << "  - orient_normals: { method: viewpoint }\n"
              << (options.complete ? "  - complete_symmetry: {}\n" : "")
              << "  - sample: { count: " << options.count
              << ", method: random, seed: 1, allow_fewer: true }\n";
        } else {
            d.kind = "scan";
            d.note = "a scan from several views: a voxel grid of " + number(diag / 100) +
                     " m (1/100 of its bounding box), normals oriented by ray casting" + units_note;
            y << "# Default pipeline for a scan (fcgrasp run "
              << fs::path(scan_path).filename().string()
              << "): sizes are 1/100 of the bounding-box diagonal (" << number(diag) << " m).\n"
              << "source: { type: " << (ext == ".pcd" ? "pcd" : "ply") << ", path: " << qpath
              << ", units: " << units << " }\nstages:\n"
              << "  - voxel_downsample: { leaf_size: " << number(diag / 100) << " }\n"
              << "  - statistical_outlier_removal: { k: 16, std_mul: 2.0 }\n"
              << "  - estimate_normals: { k: 16 }\n"
              << "  - orient_normals: { method: raycast, rays: 5 }\n"
              << "  - sample: { count: " << options.count
              << ", method: random, seed: 1, allow_fewer: true }\n";
        }
    } else if (ext == ".png" || ext == ".tif" || ext == ".tiff") {
        d.kind = "depth";
        if (options.intrinsics.empty())
            throw InputError(scan_path,
                             "a depth image needs the camera's intrinsics: give --intrinsics FILE "
                             "(a ROS CameraInfo YAML or a JSON with fx, fy, cx, cy)");
        YAML::Emitter qi;
        qi << YAML::DoubleQuoted << fs::absolute(options.intrinsics).lexically_normal().string();
        // Depth units: --depth-scale (units per metre), else the intrinsics file's, else mm.
        double metres_per_unit = 0.001;
        std::string scale_note = "millimetres";
        if (options.depth_units_per_m > 0) {
            metres_per_unit = 1.0 / options.depth_units_per_m;
            scale_note = "1/" + number(options.depth_units_per_m) + " m (--depth-scale)";
        } else if (const auto file = read_intrinsics_file(options.intrinsics).depth_scale_m) {
            metres_per_unit = *file;
            scale_note = number(*file) + " m per unit (from the intrinsics file)";
        }
        d.kind = "single view";
        d.note =
            "a depth image (a single view; depth in " + scale_note +
            "): 0.2 to 3 m, table removed, the objects on it found and grasped one by one, normals "
            "oriented away from the camera" +
            std::string(options.complete ? ", the unseen side completed by symmetry"
                                         : " (--no-complete: not completed)");
        y << "# Default pipeline for a depth image (fcgrasp run "
          << fs::path(scan_path).filename().string() << " --intrinsics ...).\n"
          << "source: { type: depth, depth: " << qpath << ", intrinsics: " << qi.c_str()
          << ", depth_scale: " << number(metres_per_unit) << " }\nstages:\n"
          << "  - depth_range: { min: 0.2, max: 3.0 }\n"
          << "  - remove_plane: { distance: 0.01 }\n"
          << "  - voxel_downsample: { leaf_size: 0.004 }\n"
          << "  - segment_objects: {}\n"
          << "  - estimate_normals: { k: 20 }\n"
          << "  - orient_normals: { method: viewpoint }\n"
          << (options.complete ? "  - complete_symmetry: {}\n" : "")
          << "  - sample: { count: " << options.count
          << ", method: random, seed: 1, allow_fewer: true }\n";
    } else {
        throw InputError(scan_path,
                         "'" + ext +
                             "' is not a known input; give a PCD or PLY scan, an "
                             "OBJ/STL/PLY mesh, a PNG/TIFF depth image or a YAML config");
    }
    // Its parameters were guessed: a stage that removes every point ends with a reason.
    y << grasp << "output: { dir: " << out << ", empty_result: reason }\n";
    d.yaml = y.str();
    return d;
}

bool is_pipeline_config(const std::string& path) {
    const std::string e = text::lower_extension(path);
    return e == ".yaml" || e == ".yml";
}

namespace {

/// "a,b[,c]" as numbers; throws InputError(option, ...) unless it has `count` finite numbers.
std::vector<double> numbers_of(const std::string& option, const std::string& text,
                               std::size_t count, const char* form) {
    std::vector<double> v;
    if (!text.empty() && text.back() == ',')
        throw InputError(option, "'" + text + "' must be " + form);
    std::stringstream ss(text);
    for (std::string part; std::getline(ss, part, ',');) {
        char* end = nullptr;
        const double x = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || !std::isfinite(x))
            throw InputError(option, "'" + text + "' must be " + form);
        v.push_back(x);
    }
    if (v.size() != count) throw InputError(option, "'" + text + "' must be " + form);
    return v;
}

}  // namespace

std::vector<std::string> object_choice_overrides(const ObjectChoice& c) {
    std::vector<std::string> o;
    if (!c.pick_pixel.empty() && !c.pick_point.empty())
        throw InputError("--pick-pixel", "give --pick-pixel or --pick-point, not both");
    if (!c.pick_pixel.empty()) {
        const auto v =
            numbers_of("--pick-pixel", c.pick_pixel, 2, "U,V (column, row), e.g. 365,322");
        if (v[0] < 0 || v[1] < 0 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1]) ||
            v[0] > 1e9 || v[1] > 1e9)
            throw InputError("--pick-pixel",
                             "'" + c.pick_pixel + "' must be whole pixels U,V >= 0 (column, row)");
        o.push_back("stages.segment_objects.pick=pixel");
        o.push_back("stages.segment_objects.pixel=[" + std::to_string(std::llround(v[0])) + ", " +
                    std::to_string(std::llround(v[1])) + "]");
    }
    if (!c.pick_point.empty()) {
        const auto v =
            numbers_of("--pick-point", c.pick_point, 3, "X,Y,Z in metres, e.g. 0.07,0.14,0.99");
        std::ostringstream p;
        p.precision(17);
        p << "stages.segment_objects.point=[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
        o.push_back("stages.segment_objects.pick=point");
        o.push_back(p.str());
    }
    if (!c.object_mask.empty()) {
        if (!fs::exists(c.object_mask))
            throw InputError(c.object_mask, "no such file (--object-mask)");
        YAML::Emitter q;
        q << YAML::DoubleQuoted << fs::absolute(c.object_mask).lexically_normal().string();
        o.push_back(std::string("source.object_mask=") + q.c_str());
    }
    if (c.max_objects) {
        if (*c.max_objects < 1)
            throw InputError("--max-objects",
                             "= " + std::to_string(*c.max_objects) + " must be >= 1");
        o.push_back("stages.segment_objects.max_objects=" + std::to_string(*c.max_objects));
    }
    return o;
}

PipelineConfig run_input_config(const RunInput& in, std::string* note) {
    if (note) note->clear();
    if (is_pipeline_config(in.input)) {
        PipelineConfig config = load_pipeline_config(in.input, in.overrides);
        if (!in.defaults.complete) drop_stage(config, "complete_symmetry");
        return config;
    }
    const DefaultPipeline p = default_pipeline(in.input, in.defaults);
    if (note) *note = p.note;
    PipelineConfig config =
        parse_pipeline_config(p.yaml, fs::current_path().string(), in.overrides, in.input);
    config.note =
        "fcgrasp run " + fs::path(in.input).filename().string() + " (no config): " + p.note;
    return config;
}

}  // namespace fcgrasp
