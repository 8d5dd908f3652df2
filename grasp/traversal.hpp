#pragma once
/// Section III-D: which cells of a regular m×m×m partition a straight line penetrates.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace fcgrasp {

/// An isothetic cube (sides parallel to the axes), metres.
struct Cube {
    Eigen::Vector3d min_corner = Eigen::Vector3d::Zero();
    double side = 1.0;

    /// Cell `index` of the m×m×m partition; index = (iz·m + iy)·m + ix.
    Cube cell(std::uint32_t index, int m) const;
    Eigen::Vector3d center() const { return min_corner + Eigen::Vector3d::Constant(0.5 * side); }
};

/// Appends to `cells` the index of every cell of the m×m×m partition of `cube` that the FULL line
/// {origin + t·direction, t ∈ R} passes through, in order along the line. This is the 3D grid walk
/// of Amanatides & Woo, which, unlike Bresenham's one-cell-per-step scan, marks every penetrated
/// cell (the modification Section III-D asks for). The line is clipped to the cube first; both
/// sides of `origin` are walked because the friction cones are double sided. `direction` need not
/// be unit but must be non-zero. Cells that the line only touches (along a face it lies in, an edge
/// or a corner) may or may not be reported.
void traverse_line(const Cube& cube, int m, const Eigen::Vector3d& origin,
                   const Eigen::Vector3d& direction, std::vector<std::uint32_t>& cells);

}  // namespace fcgrasp
