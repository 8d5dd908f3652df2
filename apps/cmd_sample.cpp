// fcgrasp sample: points with inward normals from a generated shape (torus, ellipsoid, rounded
// box, bent tube) or a mesh, as PCD.
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/pcd.hpp"
#include "pipeline/sources/analytic.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {

Command add_sample_command(CLI::App& app) {
    struct Options {
        std::string source, output, units = "m";
        TorusParams torus;
        EllipsoidParams ellipsoid;
        RoundedBoxParams box;
        BentTubeParams tube;
        // CLI11 fills vectors; the defaults are the parameters' own.
        std::vector<double> semi_axes{ellipsoid.semi_axes_m.begin(), ellipsoid.semi_axes_m.end()};
        std::vector<double> half_extents{box.half_extents_m.begin(), box.half_extents_m.end()};
        int count = 1200;
        std::uint64_t seed = 1;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "sample",
        "Sample points with inward normals, uniformly by area, from a shape with exact normals "
        "(torus, ellipsoid, rounded_box, bent_tube) or a mesh file (PLY/OBJ/STL, normals from "
        "the faces' winding) into a binary PCD");
    cmd->add_option("source", o->source, std::string(kAnalyticShapes) + ", or a mesh file")
        ->required();
    cmd->add_option("-o,--output", o->output, "output PCD")->required();
    cmd->add_option("--count", o->count, "number of points")->capture_default_str();
    cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
    cmd->add_option("--units", o->units, "mesh units: m or mm")
        ->capture_default_str()
        ->check(CLI::IsMember({"m", "mm"}));
    cmd->add_option("--major-radius", o->torus.major_radius_m, "torus R, metres")
        ->capture_default_str();
    cmd->add_option("--minor-radius", o->torus.minor_radius_m, "torus r, metres")
        ->capture_default_str();
    cmd->add_option("--semi-axes", o->semi_axes, "ellipsoid a b c, metres")
        ->expected(3)
        ->capture_default_str();
    cmd->add_option("--half-extents", o->half_extents,
                    "rounded_box: the inner box's half extents x y z, metres")
        ->expected(3)
        ->capture_default_str();
    cmd->add_option("--radius", o->box.radius_m, "rounded_box: rounding radius, metres")
        ->capture_default_str();
    cmd->add_option("--bend-radius", o->tube.bend_radius_m, "bent_tube: arc radius R, metres")
        ->capture_default_str();
    cmd->add_option("--tube-radius", o->tube.tube_radius_m, "bent_tube: tube radius r, metres")
        ->capture_default_str();
    cmd->add_option("--bend-deg", o->tube.bend_deg, "bent_tube: arc angle, degrees (0, 300]")
        ->capture_default_str();
    return [o]() {
        if (o->count < 4)
            throw InputError("count", "= " + std::to_string(o->count) + " must be >= 4");
        for (int i = 0; i < 3; ++i) {
            o->ellipsoid.semi_axes_m[static_cast<std::size_t>(i)] = o->semi_axes.at(i);
            o->box.half_extents_m[static_cast<std::size_t>(i)] = o->half_extents.at(i);
        }
        SurfacePoints points;
        if (o->source == "torus") {
            o->torus.count = o->count;
            o->torus.seed = o->seed;
            points = sample_torus(o->torus);
        } else if (o->source == "ellipsoid") {
            points = sample_ellipsoid(o->ellipsoid, o->count, o->seed);
        } else if (o->source == "rounded_box") {
            points = sample_rounded_box(o->box, o->count, o->seed);
        } else if (o->source == "bent_tube") {
            points = sample_bent_tube(o->tube, o->count, o->seed);
        } else {
            if (std::filesystem::path(o->source).extension().empty())
                throw InputError(o->source, std::string("is neither a shape (") + kAnalyticShapes +
                                                ") nor a mesh file (.ply, .obj or .stl)");
            const TriangleMesh mesh = load_mesh(o->source, o->units == "mm" ? 0.001 : 1.0);
            MeshSampleParams mp;
            mp.count = o->count;
            mp.seed = o->seed;
            points = sample_mesh_surface(mesh, mp);
        }
        write_surface_points_pcd(o->output, points);
        std::cerr << "fcgrasp sample: " << points.size() << " points written to " << o->output
                  << std::endl;
        return 0;
    };
}

}  // namespace fcgrasp
