#pragma once
/// Reading and writing surface points with normals as PCD (x y z normal_x normal_y normal_z).
#include <string>
#include <vector>

#include "geometry/cloud.hpp"
#include "grasp/planner.hpp"
#include "grasp/types.hpp"

namespace fcgrasp {

/// Reads a PCD file (DATA ascii, binary or binary_compressed) holding x y z normal_x normal_y
/// normal_z (other fields ignored). Normals are normalized to unit length. Strict, for
/// `fcgrasp grasp`: throws InputError(path, ...) for a missing file, a malformed header, missing
/// fields, a data section shorter than the header claims, any NaN/Inf coordinate or normal
/// ("point 17 has a non-finite normal"), a normal of length < 1e-6, or fewer than 4 points.
/// With `fields`, also the per-point fields `fcgrasp run` writes to points.pcd that the search
/// uses, when the file has them: orientation_confidence, observed and object (a non-finite value
/// reads as 0); one of those names that is not one float32 is an InputError. With `file_normals`,
/// also the normals as the file holds them (float32, before normalising): the Python module keeps
/// those, and normalises them in double as this reader does, so both give the search the same
/// values.
SurfacePoints read_surface_points_pcd(const std::string& path,
                                      std::vector<PointField>* fields = nullptr,
                                      std::vector<Eigen::Vector3f>* file_normals = nullptr);

/// The PointFlag bits (grasp/planner.hpp) `fcgrasp run` would give points with these fields, for
/// `fcgrasp grasp` of its points.pcd: kPointDoubtfulOrientation where orientation_confidence is
/// below plan.hand.min_orientation_confidence, kPointInferred where `observed` is below 0.5 and
/// kPointOnEdge where surface_variation is above the edge limit, which is first raised to the
/// points' noise floor (edge_limit(), written back to plan.hand.max_surface_variation). Empty
/// when no field applies.
std::vector<std::uint8_t> point_flags_from_fields(const std::vector<PointField>& fields,
                                                  std::size_t num_points, PlanParams& plan);

/// Writes points and normals as a binary PCD (lossless float32; the bytes PCL's
/// savePCDFileBinary writes for PointNormal, curvature 0) with write_file_atomically(), so no
/// half-written file. Throws InputError(path, ...) if the file cannot be written.
void write_surface_points_pcd(const std::string& path, const SurfacePoints& points);

}  // namespace fcgrasp
