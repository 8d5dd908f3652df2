#include "io/mesh_builder.hpp"

#include <limits>
#include <utility>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

using text::line_prefix;

void MeshBuilder::add_vertex(double x, double y, double z, std::size_t line) {
    const Eigen::Vector3d v = Eigen::Vector3d(x, y, z) * scale_;
    if (!v.allFinite()) {
        throw InputError(
            path_, line_prefix(line) + "vertex " + std::to_string(vertices_.size() + base_) +
                       " has a non-finite coordinate (" + number_text(x) + " " + number_text(y) +
                       " " + number_text(z) +
                       (scale_ != 1.0 ? " times scale " + number_text(scale_) : std::string()) +
                       "); all coordinates must be finite numbers");
    }
    vertices_.push_back(v);
}

TriangleMesh MeshBuilder::finish() {
    if (vertices_.size() > std::numeric_limits<std::uint32_t>::max()) {
        throw InputError(path_, "has " + std::to_string(vertices_.size()) +
                                    " vertices; at most 4294967295 are supported");
    }
    TriangleMesh mesh;
    std::size_t triangles = 0;
    for (const Polygon& poly : polygons_) triangles += poly.size >= 3 ? poly.size - 2 : 0;
    mesh.faces.reserve(triangles);
    const auto n_vertices = static_cast<std::int64_t>(vertices_.size());
    for (std::size_t f = 0; f < polygons_.size(); ++f) {
        const Polygon& poly = polygons_[f];
        const auto where = [&]() {
            return line_prefix(poly.line) + "face " + std::to_string(f + base_);
        };
        if (poly.size < 3) {
            throw InputError(path_, where() + " has " + std::to_string(poly.size) +
                                        " vertex indices; a face needs at least 3");
        }
        for (std::size_t k = 0; k < poly.size; ++k) {
            const std::int64_t index = indices_[poly.offset + k];
            if (index < 0 || index >= n_vertices) {
                throw InputError(path_, where() + " indexes vertex " +
                                            std::to_string(index + base_) + " but there are " +
                                            std::to_string(vertices_.size()) +
                                            " vertices (valid: " + std::to_string(base_) + " to " +
                                            std::to_string(n_vertices - 1 + base_) + ")");
            }
        }
        const auto first = static_cast<std::uint32_t>(indices_[poly.offset]);
        for (std::size_t k = 1; k + 1 < poly.size; ++k) {
            mesh.faces.push_back({first, static_cast<std::uint32_t>(indices_[poly.offset + k]),
                                  static_cast<std::uint32_t>(indices_[poly.offset + k + 1])});
        }
    }
    if (mesh.faces.empty()) {
        throw InputError(path_, "has no faces (" + std::to_string(vertices_.size()) +
                                    " vertices); a triangle or polygon mesh is needed");
    }
    mesh.vertices = std::move(vertices_);
    return mesh;
}

}  // namespace fcgrasp
