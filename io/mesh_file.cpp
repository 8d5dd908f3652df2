#include "io/mesh_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "io/mesh_builder.hpp"
#include "io/ply.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

// The vertex element's x y z and the face element's index list into a MeshBuilder.
class MeshRows : public PlyRowSink {
  public:
    MeshRows(MeshBuilder& builder, std::size_t vertex, std::size_t face)
        : builder_(builder), vertex_(vertex), face_(face) {}
    void begin_element(std::size_t element, std::uint64_t rows_bound) override {
        if (element == vertex_) builder_.reserve_vertices(rows_bound);
    }
    void begin_row(std::size_t element, std::size_t line) override {
        if (element == face_) builder_.begin_polygon(line);
    }
    void index(std::int64_t value) override { builder_.add_index(value); }
    void end_row(std::size_t element, const std::vector<double>& xyz, std::size_t line) override {
        if (element == vertex_) builder_.add_vertex(xyz[0], xyz[1], xyz[2], line);
    }

  private:
    MeshBuilder& builder_;
    std::size_t vertex_;
    std::size_t face_;
};

}  // namespace

TriangleMesh load_ply_mesh(const std::string& path, std::string_view data, double scale) {
    const PlyHeader header = parse_ply_header(path, data);
    std::vector<PlyElementRequest> requests(header.elements.size());
    std::size_t vertex = header.elements.size();
    std::size_t face = header.elements.size();
    for (std::size_t e = 0; e < header.elements.size(); ++e) {
        const PlyElement& element = header.elements[e];
        if (element.name == "vertex") {
            if (vertex != header.elements.size()) {
                throw InputError(path, "the PLY header has two vertex elements");
            }
            vertex = e;
            static const char* kCoords[3] = {"x", "y", "z"};
            for (const char* coord : kCoords) {
                std::size_t p = element.properties.size();
                // The last property of that name, as before the reader was shared.
                for (std::size_t q = 0; q < element.properties.size(); ++q) {
                    if (element.properties[q].name == coord) p = q;
                }
                if (p == element.properties.size()) {
                    throw InputError(path, std::string("element vertex has no property ") + coord +
                                               "; x, y and z are needed");
                }
                if (element.properties[p].is_list) {
                    throw InputError(path, std::string("vertex property ") + coord +
                                               " is a list; expected a scalar (float or double)");
                }
                requests[e].scalars.push_back(p);
            }
        } else if (element.name == "face") {
            if (face != header.elements.size()) {
                throw InputError(path, "the PLY header has two face elements");
            }
            face = e;
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (prop.name == "vertex_indices" || prop.name == "vertex_index") {
                    if (!prop.is_list || !is_integer_type(prop.value_type)) {
                        throw InputError(path, "face property " + prop.name +
                                                   " must be a list of integers, e.g. 'property "
                                                   "list uchar int " +
                                                   prop.name + "'");
                    }
                    requests[e].index_list = static_cast<int>(p);
                }
            }
            if (requests[e].index_list < 0) {
                throw InputError(path,
                                 "element face has no list property vertex_indices (or "
                                 "vertex_index)");
            }
        }
    }
    if (vertex == header.elements.size()) {
        throw InputError(path, "the PLY header has no element vertex");
    }
    if (face == header.elements.size()) {
        throw InputError(path, "the PLY header has no element face; a triangle mesh is needed");
    }
    MeshBuilder builder(path, scale);
    MeshRows rows(builder, vertex, face);
    read_ply_data(path, header, data, requests, header.elements.size(), rows);
    return builder.finish();
}

TriangleMesh load_mesh(const std::string& path, double scale) {
    if (!std::isfinite(scale) || !(scale > 0.0)) {
        throw InputError("scale", "= " + number_text(scale) +
                                      " must be a finite number > 0 (e.g. 0.001 for millimetres)");
    }
    const std::string ext = text::lower_extension(path);
    if (ext != ".ply" && ext != ".obj" && ext != ".stl") {
        throw InputError(path, "unknown mesh file extension " + text::quote_text(ext) +
                                   "; expected .ply, .obj or .stl");
    }
    const std::string data = text::read_whole_file(path, "a mesh file (.ply, .obj or .stl)");
    if (ext == ".ply") return load_ply_mesh(path, data, scale);
    if (ext == ".obj") return load_obj_mesh(path, data, scale);
    return load_stl_mesh(path, data, scale);
}

}  // namespace fcgrasp
