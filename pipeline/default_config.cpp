#include "pipeline/default_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/text_lines.hpp"
#include "pipeline/source.hpp"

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
        d.kind = "scan";
        YAML::Node src;
        src["type"] = ext == ".pcd" ? "pcd" : "ply";
        src["path"] = path;
        const double diag_file = diagonal(load_source(src).cloud.positions);
        const std::string units = choose_units(options.units, diag_file, d.note);
        const double diag = units == "mm" ? diag_file * 0.001 : diag_file;
        if (!(diag > 0.0)) throw InputError(scan_path, "all points are at one place");
        d.note = "a scan: a voxel grid of " + number(diag / 100) +
                 " m (1/100 of its bounding box), normals oriented by ray casting" + d.note;
        y << "# Default pipeline for a scan (fcgrasp run "
          << fs::path(scan_path).filename().string()
          << "): sizes are 1/100 of the bounding-box diagonal (" << number(diag) << " m).\n"
          << "source: { type: " << (ext == ".pcd" ? "pcd" : "ply") << ", path: " << qpath
          << ", units: " << units << " }\nstages:\n"
          << "  - voxel_downsample: { leaf_size: " << number(diag / 100) << " }\n"
          << "  - statistical_outlier_removal: { k: 16, std_mul: 2.0 }\n"
          << "  - estimate_normals: { k: 16 }\n"
          << "  - orient_normals: { method: raycast, rays: 5 }\n"
          << "  - sample: { count: " << options.count << ", method: random, seed: 1 }\n";
    } else if (ext == ".png" || ext == ".tif" || ext == ".tiff") {
        d.kind = "depth";
        if (options.intrinsics.empty())
            throw InputError(scan_path,
                             "a depth image needs the camera's intrinsics: give --intrinsics FILE "
                             "(a ROS CameraInfo YAML or a JSON with fx, fy, cx, cy)");
        YAML::Emitter qi;
        qi << YAML::DoubleQuoted << fs::absolute(options.intrinsics).lexically_normal().string();
        d.note =
            "a depth image: 0.2 to 3 m, table removed, the largest object kept, normals "
            "oriented away from the camera";
        y << "# Default pipeline for a depth image (fcgrasp run "
          << fs::path(scan_path).filename().string() << " --intrinsics ...).\n"
          << "source: { type: depth, depth: " << qpath << ", intrinsics: " << qi.c_str()
          << ", depth_scale: 0.001 }\nstages:\n"
          << "  - depth_range: { min: 0.2, max: 3.0 }\n"
          << "  - remove_plane: { distance: 0.01 }\n"
          << "  - voxel_downsample: { leaf_size: 0.004 }\n"
          << "  - select_cluster: { tolerance: 0.02, pick: largest }\n"
          << "  - estimate_normals: { k: 20 }\n"
          << "  - orient_normals: { method: viewpoint }\n"
          << "  - sample: { count: " << options.count << ", method: random, seed: 1 }\n";
    } else {
        throw InputError(scan_path,
                         "'" + ext +
                             "' is not a known input; give a PCD or PLY scan, an "
                             "OBJ/STL/PLY mesh, a PNG/TIFF depth image or a YAML config");
    }
    y << grasp << "output: { dir: " << out << " }\n";
    d.yaml = y.str();
    return d;
}

}  // namespace fcgrasp
