// fcgrasp sample: points with inward normals from a generated torus or a mesh, as PCD.
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/pcd.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {

Command add_sample_command(CLI::App& app) {
    struct Options {
        std::string source, output, units = "m";
        TorusParams torus;
        int count = 1200;
        std::uint64_t seed = 1;
    };
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "sample",
        "Sample points with inward normals from `torus` or a mesh file (PLY/OBJ/STL, "
        "by area, normals from the faces' winding) into a binary PCD");
    cmd->add_option("source", o->source, "torus, or a mesh file")->required();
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
    return [o]() {
        if (o->count < 4)
            throw InputError("count", "= " + std::to_string(o->count) + " must be >= 4");
        SurfacePoints points;
        if (o->source == "torus") {
            o->torus.count = o->count;
            o->torus.seed = o->seed;
            points = sample_torus(o->torus);
        } else {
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
