#pragma once
/// Triangle meshes (used by the mesh source and by the ray-casting stages): loading (PLY
/// ASCII/binary, OBJ, STL) and uniform area sampling with inward normals taken from the faces'
/// winding.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "grasp/types.hpp"

namespace fcgrasp {

struct TriangleMesh {
    std::vector<Eigen::Vector3d> vertices;            ///< metres
    std::vector<std::array<std::uint32_t, 3>> faces;  ///< indices into vertices
    /// Signed volume (divergence theorem); > 0 when the winding makes face normals point outward.
    double signed_volume() const;
};

/// Loads a mesh; `scale` converts the file's units to metres (0.001 for millimetres). Stored vertex
/// normals are ignored. Throws InputError(path, ...) for a missing/unreadable file, a malformed
/// header or body, faces indexing past the vertex list, non-finite vertices or no faces.
TriangleMesh load_mesh(const std::string& path, double scale = 1.0);

struct MeshSampleParams {
    int count = 1200;        ///< number of points, >= 1
    std::uint64_t seed = 1;  ///< a new sample per seed
};

/// Points uniformly distributed by area (face chosen by area, uniform barycentric point), each with
/// the unit normal of its face pointing INTO the object. The winding is taken as outward when the
/// signed volume is positive and inward when negative (then normals are flipped accordingly).
/// Zero-area faces are never chosen. Throws InputError("mesh", ...) if the total area is zero.
SurfacePoints sample_mesh_surface(const TriangleMesh& mesh, const MeshSampleParams& params);

}  // namespace fcgrasp
