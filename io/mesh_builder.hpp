#pragma once
/// Collects the vertices and polygons of any mesh format (PLY, OBJ, STL), then checks indices and
/// triangulates in one place, so that every format reports the same errors.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/triangle_mesh.hpp"

namespace fcgrasp {

class MeshBuilder {
  public:
    /// `scale` converts the file's units to metres. `base` is added to vertex and face numbers in
    /// messages: 1 for OBJ, whose indices are 1-based, so that the numbers match the file.
    MeshBuilder(const std::string& path, double scale, int base = 0)
        : path_(path), scale_(scale), base_(base) {}

    const std::string& path() const { return path_; }
    std::size_t vertex_count() const { return vertices_.size(); }
    std::size_t polygon_count() const { return polygons_.size(); }

    /// Adds scale·(x, y, z). Throws InputError(path, "[line N: ]vertex K has a non-finite
    /// coordinate ...") when a scaled coordinate is not finite; `line` 0 for binary input.
    void add_vertex(double x, double y, double z, std::size_t line);
    /// Starts a polygon whose indices follow through add_index.
    void begin_polygon(std::size_t line) { polygons_.push_back({indices_.size(), 0, line}); }
    void add_index(std::int64_t index) {
        indices_.push_back(index);
        ++polygons_.back().size;
    }
    void reserve_vertices(std::uint64_t n) { vertices_.reserve(static_cast<std::size_t>(n)); }

    /// The mesh, polygons fanned into triangles. Throws InputError(path, ...) for more than 2^32 -
    /// 1 vertices, a polygon of fewer than 3 indices, an index past the vertex list, or no faces.
    TriangleMesh finish();

  private:
    struct Polygon {
        std::size_t offset;
        std::size_t size;
        std::size_t line;  // 0 for binary input
    };
    std::string path_;
    double scale_;
    std::int64_t base_;
    std::vector<Eigen::Vector3d> vertices_;
    std::vector<std::int64_t> indices_;
    std::vector<Polygon> polygons_;
};

}  // namespace fcgrasp
