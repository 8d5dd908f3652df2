#include "grasp/traversal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace fcgrasp {

Cube Cube::cell(std::uint32_t index, int m) const {
    const auto um = static_cast<std::uint32_t>(m);
    const double h = side / m;
    const std::uint32_t ix = index % um, iy = (index / um) % um, iz = index / (um * um);
    return Cube{min_corner + h * Eigen::Vector3d(ix, iy, iz), h};
}

void traverse_line(const Cube& cube, int m, const Eigen::Vector3d& origin,
                   const Eigen::Vector3d& direction, std::vector<std::uint32_t>& cells) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    // Slab clipping of the infinite line to the cube: t in [t_enter, t_exit].
    double t_enter = -kInf, t_exit = kInf;
    for (int a = 0; a < 3; ++a) {
        const double lo = cube.min_corner[a], hi = lo + cube.side;
        if (direction[a] == 0.0) {
            if (origin[a] < lo || origin[a] > hi) return;
            continue;
        }
        double t0 = (lo - origin[a]) / direction[a];
        double t1 = (hi - origin[a]) / direction[a];
        if (t0 > t1) std::swap(t0, t1);
        t_enter = std::max(t_enter, t0);
        t_exit = std::min(t_exit, t1);
    }
    if (!(t_enter < t_exit)) return;

    const double h = cube.side / m;
    // The entry point lies on the cube's boundary; its cell is clamped into the grid.
    const Eigen::Vector3d entry = origin + t_enter * direction;
    int cell[3], step[3];
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        const double rel = (entry[a] - cube.min_corner[a]) / h;
        int i = static_cast<int>(std::floor(rel));
        if (direction[a] < 0.0 && rel == std::floor(rel))
            --i;  // entering through a cell's top face
        cell[a] = std::clamp(i, 0, m - 1);
        if (direction[a] > 0.0) {
            step[a] = 1;
            t_max[a] = (cube.min_corner[a] + (cell[a] + 1) * h - origin[a]) / direction[a];
            t_delta[a] = h / direction[a];
        } else if (direction[a] < 0.0) {
            step[a] = -1;
            t_max[a] = (cube.min_corner[a] + cell[a] * h - origin[a]) / direction[a];
            t_delta[a] = -h / direction[a];
        } else {
            step[a] = 0;
            t_max[a] = kInf;
            t_delta[a] = kInf;
        }
    }
    const auto um = static_cast<std::uint32_t>(m);
    // A line crosses at most 3m cells; the bound also stops the walk if rounding ever misleads it.
    for (int guard = 0; guard < 3 * m + 3; ++guard) {
        cells.push_back((static_cast<std::uint32_t>(cell[2]) * um + cell[1]) * um + cell[0]);
        const int a =
            t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
        if (t_max[a] >= t_exit) break;
        cell[a] += step[a];
        if (cell[a] < 0 || cell[a] >= m) break;
        t_max[a] += t_delta[a];
    }
}

}  // namespace fcgrasp
