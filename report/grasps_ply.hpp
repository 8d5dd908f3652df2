#pragma once
/// The grasps of a `fcgrasp.grasps/1` document as an ASCII PLY for MeshLab and CloudCompare.
///
/// Vertices (x y z float, metres; nx ny nz float, inward unit normals, zero for a concurrency
/// point; red green blue uchar): first all points in grey, in their order (vertex i = point i),
/// then for each of the `best` first grasps of the document its 4 contacts in the finger colours
/// (finger_colour_rgb(0..3)) at the document's positions, followed by its concurrency point in
/// black when the document has one. Edges (vertex1 vertex2 int, red green blue uchar): for each of
/// those grasps with a concurrency point, the 4 lines of force from each contact vertex to the
/// concurrency vertex, in the finger's colour.
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fcgrasp {

/// Writes the PLY to `path` with write_file_atomically(). `normals` point into the object and
/// have the size of `points`; `best` >= 0 grasps are drawn (fewer if the document has fewer).
/// Throws InputError("grasps_ply", ...) for differing sizes or best < 0, as
/// check_grasps_document() and check_grasps_points() with subject "grasps_ply", and
/// InputError(path, ...) if the file cannot be written.
void write_grasps_ply(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      int best = 10);

}  // namespace fcgrasp
