#pragma once
/// Triangle meshes from files: PLY (ascii and binary, through io/ply.hpp), OBJ and STL (ascii and
/// binary). Stored vertex normals are ignored; faces keep the file's winding (see
/// geometry/triangle_mesh.hpp for orienting them).
#include <string>
#include <string_view>

#include "geometry/triangle_mesh.hpp"

namespace fcgrasp {

/// Loads a mesh chosen by extension (.ply, .obj, .stl, case-insensitive); `scale` converts the
/// file's units to metres (0.001 for millimetres). Throws InputError("scale", ...) for a scale
/// that is not finite and > 0, and InputError(path, ...) for a missing/unreadable file, an
/// unknown extension, a malformed header or body, faces indexing past the vertex list,
/// non-finite vertices or no faces.
TriangleMesh load_mesh(const std::string& path, double scale = 1.0);

/// The readers behind load_mesh, on a file's bytes `data`; `path` names it in messages.
TriangleMesh load_ply_mesh(const std::string& path, std::string_view data, double scale);
TriangleMesh load_obj_mesh(const std::string& path, std::string_view data, double scale);
TriangleMesh load_stl_mesh(const std::string& path, std::string_view data, double scale);

}  // namespace fcgrasp
