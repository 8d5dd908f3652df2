#pragma once
/// Reading and writing surface points with normals as PCD (x y z normal_x normal_y normal_z).
#include <string>
#include <vector>

#include "geometry/cloud.hpp"
#include "grasp/types.hpp"

namespace fcgrasp {

/// Reads a PCD file (DATA ascii, binary or binary_compressed) holding x y z normal_x normal_y
/// normal_z (other fields ignored). Normals are normalized to unit length. Strict, for
/// `fcgrasp grasp`: throws InputError(path, ...) for a missing file, a malformed header, missing
/// fields, a data section shorter than the header claims, any NaN/Inf coordinate or normal
/// ("point 17 has a non-finite normal"), a normal of length < 1e-6, or fewer than 4 points.
/// With `fields`, also the per-point fields `fcgrasp run` writes to points.pcd that the search
/// uses, when the file has them: orientation_confidence and observed (a non-finite value reads as
/// 0); one of those names that is not one float32 is an InputError.
SurfacePoints read_surface_points_pcd(const std::string& path,
                                      std::vector<PointField>* fields = nullptr);

/// Writes points and normals as a binary PCD (lossless float32; the bytes PCL's
/// savePCDFileBinary writes for PointNormal, curvature 0) with write_file_atomically(), so no
/// half-written file. Throws InputError(path, ...) if the file cannot be written.
void write_surface_points_pcd(const std::string& path, const SurfacePoints& points);

}  // namespace fcgrasp
