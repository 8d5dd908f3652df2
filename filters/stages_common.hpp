#pragma once
/// Helpers shared by the filter stages: input checks, finite-only copies, PCL conversions and a
/// portable seeded RNG.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "filters/cloud.hpp"

namespace fcgrasp {

/// Throws InputError(stage, ...) unless `in` is consistent: at least one point, every optional
/// per-point field empty or of size() entries, width·height == size() when organised, and
/// non-finite positions only in organised clouds.
void check_stage_input(const char* stage, const Cloud& in);

/// Indices of the points with finite positions, ascending.
std::vector<std::uint32_t> finite_indices(const Cloud& in);

/// The unorganised copy of `in` without its non-finite points (all fields carried over); adds
/// the counter "non_finite_dropped" to `report`.
Cloud finite_copy(const Cloud& in, StageReport& report);

/// Throws InputError(stage, "removed every point (N in): <hint>") when `kept` is 0.
void require_points_left(const char* stage, std::size_t kept, std::size_t in,
                         const std::string& hint);

/// The positions as float32 PCL points (metres), same order. Positions must be finite.
pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl_xyz(const std::vector<Eigen::Vector3d>& positions);

/// A uniform integer in [0, bound) from `rng` by rejection, identical on every platform (unlike
/// std::uniform_int_distribution, whose algorithm is implementation-defined). `bound` > 0.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound);

/// "[x, y, z]" with shortest round-trip formatting, for error messages.
std::string vector_text(const Eigen::Vector3d& v);

/// A number with shortest round-trip formatting ("0.004", not "0.004000"), for error messages.
std::string number_text(double value);

}  // namespace fcgrasp
