// fcgrasp render-depth MESH -o DIR: a posed multi-view depth sequence of a mesh (ray cast with
// Embree): 16-bit PNGs, a TUM trajectory and the intrinsics, the input of a `type: depth` source.
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/commands.hpp"
#include "geometry/render_depth.hpp"
#include "geometry/table_scene.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
/// Metres per unit of the written PNGs (millimetres).
constexpr double kDepthScale = 0.001;

std::string format_number(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

/// `count` unit directions spread evenly over the sphere (a Fibonacci spiral: equal-area bands
/// in z, golden-angle steps in azimuth), rotated about z by `azimuth_offset_rad`. The extreme
/// bands sit at z = ±(1 − 1/count), so the top and bottom are seen nearly head-on.
std::vector<Eigen::Vector3d> sphere_directions(int count, double azimuth_offset_rad) {
    const double golden_angle = kPi * (3.0 - std::sqrt(5.0));
    std::vector<Eigen::Vector3d> out;
    for (int i = 0; i < count; ++i) {
        const double z = 1.0 - (2.0 * i + 1.0) / count;
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        const double azimuth = azimuth_offset_rad + golden_angle * i;
        out.emplace_back(r * std::cos(azimuth), r * std::sin(azimuth), z);
    }
    return out;
}

std::string frame_name(int index, int views) {
    const int digits = std::max(2, static_cast<int>(std::to_string(views - 1).size()));
    std::ostringstream name;
    name << "depth_" << std::setw(digits) << std::setfill('0') << index << ".png";
    return name.str();
}

cv::Mat to_millimetre_png(const std::vector<float>& depth_m, const CameraIntrinsics& k) {
    cv::Mat image(static_cast<int>(k.height), static_cast<int>(k.width), CV_16UC1, cv::Scalar(0));
    for (std::uint32_t v = 0; v < k.height; ++v) {
        for (std::uint32_t u = 0; u < k.width; ++u) {
            const double d = depth_m[v * k.width + u];
            if (d <= 0.0) continue;
            const double units = std::round(d / kDepthScale);
            if (units > 65535.0) {
                throw InputError("--distance", "a depth of " + format_number(d) +
                                                   " m does not fit a 16-bit PNG in millimetres "
                                                   "(<= 65.535 m); use a smaller distance");
            }
            // A hit closer than half a millimetre would read as "no depth"; keep it as 1 mm.
            image.at<std::uint16_t>(static_cast<int>(v), static_cast<int>(u)) =
                static_cast<std::uint16_t>(std::max(1.0, units));
        }
    }
    return image;
}

void write_png(const fs::path& path, const cv::Mat& image) {
    bool ok = false;
    try {
        ok = cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 9});
    } catch (const cv::Exception& e) {
        throw InputError(path.string(), std::string("OpenCV could not write the PNG: ") + e.what());
    }
    if (!ok) throw InputError(path.string(), "OpenCV could not write the PNG");
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw InputError(path.string(), "cannot write the file");
}

}  // namespace

Command add_render_command(CLI::App& app) {
    struct Options {
        std::string mesh, output, units = "m";
        int views = 12, width = 320, height = 240;
        double fx = 300.0, fy = 300.0, distance_m = 0.25;
        std::uint64_t seed = 1;
        bool quiet = false;
        // --table: the mesh stood on a table, cameras around it at a height.
        bool table = false;
        double camera_height_m = 0.35, azimuth_deg = 0.0;
        std::optional<double> look_at_height_m;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "render-depth",
        "Render a mesh from cameras spread over a sphere around it into a posed depth sequence: "
        "DIR/depth_NN.png (16-bit, millimetres, 0 = no surface), DIR/trajectory.txt (TUM, "
        "T_world_camera, world = the mesh's frame in metres), DIR/intrinsics.json, DIR/README.md. "
        "Other depth_*.png files in DIR are removed");
    cmd->add_option("mesh", o->mesh, "mesh file (PLY/OBJ/STL)")->required();
    cmd->add_option("-o,--output", o->output, "output folder")->required();
    cmd->add_option("--units", o->units, "mesh units: m or mm")->capture_default_str();
    cmd->add_option("--views", o->views, "number of cameras, 1..1000")->capture_default_str();
    cmd->add_option("--width", o->width, "image columns, pixels")->capture_default_str();
    cmd->add_option("--height", o->height, "image rows, pixels")->capture_default_str();
    cmd->add_option("--fx", o->fx, "focal length along x, pixels")->capture_default_str();
    cmd->add_option("--fy", o->fy, "focal length along y, pixels")->capture_default_str();
    cmd->add_option("--distance", o->distance_m,
                    "camera distance from the mesh's bounding-box centre, metres; the bounding "
                    "sphere must fit in the view")
        ->capture_default_str();
    cmd->add_option("--seed", o->seed, "seed of the azimuth offset of the camera layout")
        ->capture_default_str();
    cmd->add_flag("--table", o->table,
                  "stand the mesh on a table (the plane z = 0 under its lowest point, its +z up, "
                  "its bounding box centred over the origin; a 1.2 m square table in the images) "
                  "and place the --views cameras evenly around it, --distance from its vertical "
                  "axis and --camera-height above the table, each looking at the axis at "
                  "--look-at-height: single views of an object on a table");
    CLI::Option* camera_height = cmd->add_option("--camera-height", o->camera_height_m,
                                                 "--table: camera height above the table, metres")
                                     ->capture_default_str();
    cmd->add_option("--look-at-height", o->look_at_height_m,
                    "--table: height of the point the cameras look at, metres (default: half "
                    "the object's height)");
    CLI::Option* azimuth =
        cmd->add_option("--azimuth", o->azimuth_deg,
                        "--table: azimuth of the first camera, degrees from +x towards +y")
            ->capture_default_str();
    cmd->add_flag("-q,--quiet", o->quiet, "no progress on stderr");
    return [o, camera_height, azimuth]() {
        if (o->units != "m" && o->units != "mm")
            throw InputError("--units", "'" + o->units + "' must be m or mm");
        if (o->views < 1 || o->views > 1000)
            throw InputError("--views", "= " + std::to_string(o->views) + " must be in [1, 1000]");
        if (o->width < 1 || o->width > 8192)
            throw InputError("--width", "= " + std::to_string(o->width) + " must be in [1, 8192]");
        if (o->height < 1 || o->height > 8192)
            throw InputError("--height",
                             "= " + std::to_string(o->height) + " must be in [1, 8192]");
        if (!std::isfinite(o->fx) || o->fx <= 0.0)
            throw InputError("--fx", "= " + format_number(o->fx) + " must be finite and > 0");
        if (!std::isfinite(o->fy) || o->fy <= 0.0)
            throw InputError("--fy", "= " + format_number(o->fy) + " must be finite and > 0");
        if (!std::isfinite(o->distance_m) || o->distance_m <= 0.0)
            throw InputError("--distance",
                             "= " + format_number(o->distance_m) + " must be finite and > 0");

        CameraIntrinsics k;
        k.fx = o->fx;
        k.fy = o->fy;
        k.width = static_cast<std::uint32_t>(o->width);
        k.height = static_cast<std::uint32_t>(o->height);
        k.cx = (o->width - 1) / 2.0;
        k.cy = (o->height - 1) / 2.0;

        if (!o->table &&
            (camera_height->count() > 0 || o->look_at_height_m || azimuth->count() > 0))
            throw InputError("--camera-height",
                             "--camera-height, --look-at-height and --azimuth "
                             "place --table cameras: give --table too");
        if (o->table && (!std::isfinite(o->camera_height_m) || o->camera_height_m <= 0.0))
            throw InputError("--camera-height", "= " + format_number(o->camera_height_m) +
                                                    " must be finite and > 0 (metres)");
        if (o->table && (!std::isfinite(o->azimuth_deg)))
            throw InputError("--azimuth", "must be finite (degrees)");
        if (o->look_at_height_m && !std::isfinite(*o->look_at_height_m))
            throw InputError("--look-at-height", "must be finite (metres)");
        const TriangleMesh loaded = load_mesh(o->mesh, o->units == "mm" ? 0.001 : 1.0);
        TableScene scene;
        if (o->table) scene = stand_on_table(loaded);
        const TriangleMesh& object = o->table ? scene.object : loaded;
        const TriangleMesh& mesh = o->table ? scene.with_table : loaded;
        Eigen::Vector3d lo = object.vertices.front(), hi = lo;
        for (const Eigen::Vector3d& p : object.vertices) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        const Eigen::Vector3d centre = (lo + hi) / 2.0;
        double radius_m = 0.0;
        for (const Eigen::Vector3d& p : object.vertices)
            radius_m = std::max(radius_m, (p - centre).norm());
        const double target_height_m = o->look_at_height_m.value_or(scene.height / 2.0);
        // A table camera's distance to the object's centre, for the fit below.
        const double view_distance_m =
            o->table ? std::hypot(o->distance_m, o->camera_height_m - centre.z()) : o->distance_m;
        // The bounding sphere must fit in the narrower half field of view (to the outermost pixel
        // centres), so every view sees the whole object.
        const double half_fov_rad = std::min(std::atan(k.cx / k.fx), std::atan(k.cy / k.fy));
        const double min_distance_m = radius_m / std::sin(half_fov_rad);
        if (!(view_distance_m >= min_distance_m)) {
            throw InputError("--distance",
                             "= " + format_number(o->distance_m) +
                                 " m: the mesh's bounding sphere (radius " +
                                 format_number(std::round(radius_m * 1000.0) / 1000.0) +
                                 " m) does not fit in the view; use >= " +
                                 format_number(std::ceil(min_distance_m * 1000.0) / 1000.0) +
                                 " m or a smaller --fx/--fy");
        }

        // The raw 53 bits of the generator, so the layout is the same on every standard library.
        std::mt19937_64 rng(o->seed);
        const double azimuth_offset_rad = 2.0 * kPi * static_cast<double>(rng() >> 11) * 0x1.0p-53;
        std::vector<Eigen::Isometry3d> cameras;
        if (o->table) {
            cameras = table_cameras(o->views, o->distance_m, o->camera_height_m, target_height_m,
                                    o->azimuth_deg * kPi / 180.0);
        } else {
            for (const Eigen::Vector3d& d : sphere_directions(o->views, azimuth_offset_rad))
                cameras.push_back(look_at(centre + o->distance_m * d, centre));
        }

        const fs::path out_dir(o->output);
        std::error_code ec;
        if (fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec))
            throw InputError("--output", "'" + o->output + "' exists and is not a folder");
        const fs::path tmp = out_dir / (".tmp-" + std::to_string(::getpid()));
        fs::remove_all(tmp, ec);
        fs::create_directories(tmp, ec);
        if (ec)
            throw InputError("--output", "cannot create '" + tmp.string() + "': " + ec.message());
        struct Cleanup {
            fs::path dir;
            ~Cleanup() {
                std::error_code e;
                fs::remove_all(dir, e);
            }
        } cleanup{tmp};

        std::ostringstream trajectory;
        const std::string world =
            o->table
                ? "the table's frame (the mesh's frame moved by " +
                      format_number(scene.offset.x()) + ", " + format_number(scene.offset.y()) +
                      ", " + format_number(scene.offset.z()) + " m: lowest point on z = 0)"
                : "the mesh's frame";
        trajectory << "# T_world_camera of each depth_NN.png, world = " << world << ", metres\n"
                   << "# timestamp tx ty tz qx qy qz qw\n"
                   << std::fixed << std::setprecision(9);
        std::set<std::string> written;
        std::size_t pixels_with_depth = 0;
        for (int i = 0; i < o->views; ++i) {
            if (g_interrupted) {
                std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C, nothing written"
                          << std::endl;
                return 130;
            }
            const Eigen::Isometry3d& T_world_camera = cameras[static_cast<std::size_t>(i)];
            const std::vector<float> depth_m = render_depth(mesh, k, T_world_camera);
            const cv::Mat image = to_millimetre_png(depth_m, k);
            pixels_with_depth += static_cast<std::size_t>(cv::countNonZero(image));
            const std::string name = frame_name(i, o->views);
            write_png(tmp / name, image);
            written.insert(name);
            const Eigen::Quaterniond q(T_world_camera.linear());
            const Eigen::Vector3d& t = T_world_camera.translation();
            trajectory << i << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " "
                       << q.y() << " " << q.z() << " " << q.w() << "\n";
            if (!o->quiet)
                std::cerr << "fcgrasp render-depth: " << name << ": " << cv::countNonZero(image)
                          << " pixels with depth" << std::endl;
        }
        write_text(tmp / "trajectory.txt", trajectory.str());

        const nlohmann::json intrinsics = {{"fx", k.fx}, {"fy", k.fy},       {"cx", k.cx},
                                           {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
        write_text(tmp / "intrinsics.json", intrinsics.dump(2) + "\n");

        std::ostringstream command;
        command << "fcgrasp render-depth " << o->mesh << " --units " << o->units << " -o "
                << o->output << " --views " << o->views << " --width " << o->width << " --height "
                << o->height << " --fx " << format_number(o->fx) << " --fy " << format_number(o->fy)
                << " --distance " << format_number(o->distance_m);
        if (o->table)
            command << " --table --camera-height " << format_number(o->camera_height_m)
                    << " --look-at-height " << format_number(target_height_m) << " --azimuth "
                    << format_number(o->azimuth_deg);
        else
            command << " --seed " << o->seed;
        const std::string layout =
            o->table
                ? " cameras evenly spread around the mesh stood on a table (a 1.2 m square on "
                  "z = 0; the mesh moved by (" +
                      format_number(scene.offset.x()) + ", " + format_number(scene.offset.y()) +
                      ", " + format_number(scene.offset.z()) +
                      ") m so that its lowest point lies on the table and its bounding box is "
                      "centred over the origin), " +
                      format_number(o->distance_m) + " m from its vertical axis and " +
                      format_number(o->camera_height_m) +
                      " m above the table, each looking at the axis " +
                      format_number(target_height_m) +
                      " m above the table: each image is a single view of an object on a "
                      "table, the table in it too.\n\n"
                : " cameras spread over a sphere of radius " + format_number(o->distance_m) +
                      " m around the mesh's bounding-box centre, each looking at that centre. "
                      "The cameras follow a Fibonacci spiral (equal-area bands in z from near "
                      "the top to near the bottom, golden-angle steps in azimuth, the azimuth "
                      "offset drawn from the seed), so together they see the whole "
                      "surface.\n\n";
        std::ostringstream readme;
        readme
            << "# " << out_dir.filename().string() << "\n\n"
            << "A synthetic posed depth sequence: `" << fs::path(o->mesh).filename().string()
            << "` ray cast (Embree, exact first hits, no noise) from " << o->views << layout
            << "- `depth_NN.png`: " << o->width << "x" << o->height
            << " 16-bit PNG, depth along the optical axis in millimetres (depth_scale "
            << format_number(kDepthScale) << "), rounded; 0 = no surface.\n"
            << "- `trajectory.txt`: TUM format `timestamp tx ty tz qx qy qz qw`, line N for "
               "`depth_NN.png` (timestamps 0, 1, 2, ...): T_world_camera, world = R·p + t, where "
               "the world is "
            << world
            << " in metres and the camera looks along +z with x "
               "right and y down.\n"
            << "- `intrinsics.json`: pinhole fx, fy, cx, cy (pixels; pixel (u, v) sees along "
               "((u - cx)/fx, (v - cy)/fy, 1)), width, height.\n\n"
            << "Made with:\n\n```\n"
            << command.str() << "\n```\n\n"
            << "The images derive from the mesh: its origin and licence apply to them.\n";
        write_text(tmp / "README.md", readme.str());

        // Move the set into place; depth images of an earlier run with more views go too.
        for (const auto& entry : fs::directory_iterator(out_dir)) {
            const std::string name = entry.path().filename().string();
            if (name.rfind("depth_", 0) == 0 && entry.path().extension() == ".png" &&
                !written.count(name))
                fs::remove(entry.path(), ec);
        }
        for (const auto& entry : fs::directory_iterator(tmp)) {
            fs::rename(entry.path(), out_dir / entry.path().filename(), ec);
            if (ec)
                throw InputError("--output", "cannot move '" + entry.path().string() +
                                                 "' into place: " + ec.message());
        }
        if (!o->quiet)
            std::cerr << "fcgrasp render-depth: " << o->views << " views, " << pixels_with_depth
                      << " pixels with depth, written to " << o->output << std::endl;
        return 0;
    };
}

}  // namespace fcgrasp
