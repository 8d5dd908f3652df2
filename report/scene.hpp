#pragma once
/// What every panel of the report draws on: the view fitted to the object and its grasps, and the
/// shaded surface at render resolution.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "report/canvas.hpp"
#include "report/grasps_document.hpp"
#include "report/report.hpp"
#include "report/view.hpp"

namespace fcgrasp {

/// The view, the drawn surface and the sizes derived from the object.
struct ReportScene {
    View view;
    /// The points as shaded discs, with depth; panels draw on faded copies of it.
    Canvas surface;
    /// Height of the drawn friction cones, metres: 0.3 of the half diagonal of the points' box.
    double cone_height_m = 0.0;
    /// The document's friction cone half angle, radians; 0 when it has no grasps.
    double half_angle_rad = 0.0;
    /// How many of the points are inferred (drawn in inferred_bgr()).
    std::size_t num_inferred = 0;
};

/// The scene of `points` and `normals` (world, metres; checked, non-empty, same size) and the
/// document's `grasps`: the view looks as view_rotation() with the options' tilt and turn and is
/// fitted to the points, the concurrency points within 3 half diagonals of the points' box centre,
/// and the cone tips of the two best grasps. The discs have 0.9 times the median point spacing as
/// radius; points with a nonzero `inferred` entry are tinted.
ReportScene make_scene(const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Eigen::Vector3d>& normals,
                       const std::vector<DocGrasp>& grasps, double half_angle_deg,
                       const ReportOptions& options, const std::vector<std::uint8_t>& inferred);

}  // namespace fcgrasp
