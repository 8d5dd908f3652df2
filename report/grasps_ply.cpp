#include "report/grasps_ply.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <sstream>

#include "grasp/error.hpp"
#include "io/atomic_file.hpp"
#include "report/colours.hpp"
#include "report/grasps_document.hpp"

namespace fcgrasp {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

struct Vertex {
    Eigen::Vector3d position;
    Eigen::Vector3d normal;
    Rgb colour;
};

struct Edge {
    std::size_t a, b;
    Rgb colour;
};

std::string number(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.9g", value);
    return buffer;
}

}  // namespace

void write_grasps_ply(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      int best) {
    if (normals.size() != points.size())
        throw InputError("grasps_ply", std::to_string(points.size()) + " points but " +
                                           std::to_string(normals.size()) + " normals");
    if (best < 0)
        throw InputError("grasps_ply", "best = " + std::to_string(best) + " must be >= 0");
    check_grasps_document(grasps_doc, "grasps_ply");
    check_grasps_points(grasps_doc, points, "grasps_ply");

    std::vector<Vertex> vertices;
    std::vector<Edge> edges;
    for (std::size_t i = 0; i < points.size(); ++i)
        vertices.push_back({points[i], normals[i], {{150, 150, 150}}});
    const std::vector<DocGrasp> grasps = read_grasps(grasps_doc);
    const std::size_t shown = std::min(grasps.size(), static_cast<std::size_t>(best));
    for (std::size_t i = 0; i < shown; ++i) {
        const DocGrasp& g = grasps[i];
        const std::size_t first = vertices.size();
        for (int k = 0; k < 4; ++k)
            vertices.push_back({g.positions[k], g.normals[k], finger_colour_rgb(k)});
        if (g.concurrency) {
            const std::size_t centre = vertices.size();
            vertices.push_back({*g.concurrency, Eigen::Vector3d::Zero(), {{0, 0, 0}}});
            for (int k = 0; k < 4; ++k) edges.push_back({first + k, centre, finger_colour_rgb(k)});
        }
    }

    std::ostringstream out;
    out << "ply\nformat ascii 1.0\n";
    if (grasps_doc.contains("run_id") && grasps_doc["run_id"].is_string())
        out << "comment fcgrasp run_id " << grasps_doc["run_id"].get<std::string>() << "\n";
    out << "comment fcgrasp grasps: the first " << points.size()
        << " vertices are the points (grey, "
        << "metres, inward normals); then per grasp, best first (" << shown << " of "
        << grasps.size() << "), its 4 contacts (red, blue, green, orange) and its concurrency "
        << "point (black); edges are the lines of force\n"
        << "element vertex " << vertices.size() << "\n"
        << "property float x\nproperty float y\nproperty float z\n"
        << "property float nx\nproperty float ny\nproperty float nz\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        << "element edge " << edges.size() << "\n"
        << "property int vertex1\nproperty int vertex2\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        << "end_header\n";
    for (const Vertex& v : vertices)
        out << number(v.position.x()) << ' ' << number(v.position.y()) << ' '
            << number(v.position.z()) << ' ' << number(v.normal.x()) << ' ' << number(v.normal.y())
            << ' ' << number(v.normal.z()) << ' ' << int(v.colour[0]) << ' ' << int(v.colour[1])
            << ' ' << int(v.colour[2]) << '\n';
    for (const Edge& e : edges)
        out << e.a << ' ' << e.b << ' ' << int(e.colour[0]) << ' ' << int(e.colour[1]) << ' '
            << int(e.colour[2]) << '\n';
    write_file_atomically(path, out.str());
}

}  // namespace fcgrasp
