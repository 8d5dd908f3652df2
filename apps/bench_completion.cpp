// fcgrasp bench completion: each object stood on a table and seen from `views` azimuths by one
// Kinect-like camera; each view through the default depth pipeline (`fcgrasp run DEPTH.png
// --intrinsics K.json`, completion on), measured against the mesh (pipeline/ground_truth.hpp).
#include "apps/bench_completion.hpp"

#include <unistd.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "apps/bench_common.hpp"
#include "apps/commands.hpp"
#include "geometry/table_scene.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/ground_truth.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Object {
    std::string name, what;
    TriangleMesh mesh;  ///< its own frame, metres, +z up
    /// Which views the aim applies to: every view of an upright object with a vertical
    /// mirror plane, two, or an axis; for the duck (mirror plane y = 0) the views of its side
    /// (within 25° of the plane's normal); none for the banana lying on its side.
    enum class Aim { kEveryView, kSideViews, kNone } aim;
    bool applies(double azimuth_rad) const {
        return aim == Aim::kEveryView ||
               (aim == Aim::kSideViews &&
                std::abs(std::sin(azimuth_rad)) >= std::cos(25 * kPi / 180));
    }
};

Object make_object(const std::string& name, const BenchCompletionOptions& o) {
    if (name == "duck")
        return {name, "LineMOD duck (`" + o.duck + "`), standing", load_mesh(o.duck, 0.001),
                Object::Aim::kSideViews};
    if (name == "banana")
        return {name, "YCB banana (`" + o.banana + "`), lying on its side",
                load_mesh(o.banana, 1.0), Object::Aim::kNone};
    if (name == "box")
        return {name, "box 8 x 6 x 12 cm, standing", box_mesh({0.08, 0.06, 0.12}, 0.5),
                Object::Aim::kEveryView};
    if (name == "cylinder")
        return {name, "cylinder r 3.5 cm, h 12 cm, standing", cylinder_mesh(0.035, 0.12),
                Object::Aim::kEveryView};
    if (name == "bowl")
        return {name, "bowl r 7 cm, h 6 cm, wall 4 mm", bowl_mesh(0.07, 0.06, 0.004),
                Object::Aim::kEveryView};
    throw InputError("--objects", "'" + name + "' must be duck, banana, box, cylinder or bowl");
}

std::string pct(double share) { return fmt(100.0 * share, 1); }

}  // namespace

int bench_completion(const BenchCompletionOptions& o) {
    if (o.views < 1 || o.views > 72)
        throw InputError("--views", "= " + std::to_string(o.views) + " must be in 1..72");
    if (!(o.noise_mm >= 0.0) || o.noise_mm > 10.0)
        throw InputError("--noise-mm", "= " + fmt(o.noise_mm) + " must be in [0, 10]");
    const std::string load_at_start = machine();
    namespace fs = std::filesystem;
    const fs::path scratch =
        o.keep.empty()
            ? fs::temp_directory_path() / ("fcgrasp-bench-completion-" + std::to_string(::getpid()))
            : fs::path(o.keep);
    struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code ec;
            if (!dir.empty()) fs::remove_all(dir, ec);
        }
    } cleanup{o.keep.empty() ? scratch : fs::path()};

    std::ostringstream md, detail;
    const auto now = std::time(nullptr);
    md << "Measured " << std::put_time(std::gmtime(&now), "%Y-%m-%d") << " on " << load_at_start
       << ", Release build. Command: `build/bin/fcgrasp bench completion --views " << o.views
       << (o.noise_mm > 0 ? " --noise-mm " + fmt(o.noise_mm, 2) : std::string());
    for (const std::string& set : o.overrides) md << " --set " << set;
    if (o.objects != BenchCompletionOptions{}.objects)
        for (const std::string& name : o.objects)
            md << (&name == &o.objects[0] ? " --objects " : " ") << name;
    md << "`.\n\n"
       << "Each object stands on a 1.2 m table and is seen by one 640 x 480 camera (525 px) "
          "0.45 m from its axis and 0.35 m above the table, looking at its mid-height, from "
       << o.views
       << " azimuths evenly spread; each view goes through the default depth pipeline (`fcgrasp "
          "run DEPTH.png --intrinsics K.json`: completion on, the default grasp search with the "
          "overrides in the command). "
          "*on surface*: inferred points within 3 mm of the mesh; *covered*: the mesh's area "
          "within 3 mm of a point, seen only -> seen and inferred; *top-10 hold*: each of the "
          "10 best grasps moved to the nearest mesh points with the mesh's inward normals, then "
          "the exact test (16-edge cones, 10 deg); *all inferred*: grasps among those with no "
          "observed contact. Medians over the views, except the hold columns.\n\n"
       << "| object | views with grasps | symmetry found | inferred on surface | covered | "
          "top-10 hold, all views | worst aimed view | all inferred | completion (ms) | run (s) | "
          "aim (>= 80% every aimed view) |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    detail << "Per view (azimuth, * where the aim applies: grasps held of the top 10, or the "
              "reason there were none):\n\n";
    bool all_met = true;
    for (const std::string& name : o.objects) {
        const Object object = make_object(name, o);
        std::vector<double> on_surface, before, after, completion_ms, run_s;
        std::size_t with_grasps = 0, hold = 0, checked = 0, all_inferred = 0, aim_views = 0;
        double worst = 1.0;  // over the views the aim applies to
        bool met = object.aim != Object::Aim::kNone;
        std::map<std::string, int> kinds;
        detail << "- " << name << ":";
        for (int v = 0; v < o.views; ++v) {
            if (g_interrupted) {
                std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C" << std::endl;
                return 130;
            }
            SingleViewSetup setup;
            setup.azimuth_rad = 2.0 * kPi * v / o.views;
            setup.noise_m = o.noise_mm / 1000.0;
            setup.noise_seed = static_cast<std::uint64_t>(v + 1);
            setup.scratch_dir = (scratch / (name + "_" + std::to_string(v))).string();
            setup.overrides = o.overrides;
            const SingleViewRun r = run_single_view(object.mesh, setup);
            const CompletionTruth& t = r.truth;
            if (t.inferred > 0) on_surface.push_back(t.inferred_on_surface);
            before.push_back(t.covered_before);
            after.push_back(t.covered_after);
            completion_ms.push_back(1e3 * r.completion_s);
            run_s.push_back(r.total_s);
            ++kinds[r.symmetry.empty() ? "none" : r.symmetry];
            const int azimuth = static_cast<int>(std::lround(360.0 * v / o.views));
            const bool aimed = object.applies(setup.azimuth_rad);
            const double share =
                t.top_checked > 0 ? static_cast<double>(t.top_hold) / t.top_checked : 0.0;
            if (aimed) {
                ++aim_views;
                worst = std::min(worst, share);
                met &= share >= 0.8 && t.top_all_inferred == 0;
            }
            all_inferred += t.top_all_inferred;
            if (t.top_checked > 0) {
                ++with_grasps;
                hold += t.top_hold;
                checked += t.top_checked;
                detail << " " << azimuth << "°" << (aimed ? "*" : "") << ": " << t.top_hold << "/"
                       << t.top_checked
                       << (t.top_all_inferred
                               ? " (" + std::to_string(t.top_all_inferred) + " all inferred)"
                               : std::string())
                       << ";";
            } else {
                detail << " " << azimuth << "°" << (aimed ? "*" : "") << ": none ("
                       << r.reason.substr(0, 80) << ");";
            }
            std::cerr << "bench completion: " << name << " " << azimuth
                      << " deg: " << (r.symmetry.empty() ? "no completion" : r.symmetry) << ", "
                      << t.top_hold << "/" << t.top_checked << " hold, "
                      << fmt(1e3 * r.completion_s, 0) << " ms completion" << std::endl;
        }
        detail << "\n";
        std::string found;
        for (const auto& [kind, count] : kinds)
            found += (found.empty() ? "" : ", ") + kind + " " + std::to_string(count);
        if (aim_views > 0) all_met &= met;
        md << "| " << object.what << " | " << with_grasps << "/" << o.views << " | " << found
           << " | " << pct(median(on_surface)) << "% | " << pct(median(before)) << "% -> "
           << pct(median(after)) << "% | " << hold << "/" << checked << " ("
           << pct(checked ? static_cast<double>(hold) / checked : 0.0) << "%) | "
           << (aim_views ? pct(worst) + "% (" + std::to_string(aim_views) + " views)"
                         : std::string("-"))
           << " | " << all_inferred << " | " << fmt(median(completion_ms), 0) << " | "
           << fmt(median(run_s), 2) << " | "
           << (aim_views == 0 ? "(not an aim)"
               : met          ? "met"
                              : "**not met**")
           << " |\n";
    }
    md << "\n" << detail.str();
    std::cout << md.str();
    write_section(o.output, "completion", md.str());
    std::cerr << "bench completion: the aim (upright symmetric objects) is "
              << (all_met ? "met" : "not met") << "; section written to " << o.output << std::endl;
    return 0;
}

}  // namespace fcgrasp
