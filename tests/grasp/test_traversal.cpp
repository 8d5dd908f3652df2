// traverse_line (Section III-D) against a brute-force slab test of every cell, and Cube::cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "grasp/traversal.hpp"

namespace fcgrasp {
namespace {

/// Uniform in [0, 1) from the top 53 bits: the same stream on every platform.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double uniform(std::mt19937_64& rng, double lo, double hi) {
    return lo + (hi - lo) * uniform01(rng);
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    while (true) {
        const Eigen::Vector3d v(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
        const double n = v.norm();
        if (n > 0.1 && n <= 1.0) return v / n;
    }
}

/// Length of the intersection of the infinite line with the closed box, computed by the slab
/// method; negative (the gap between the slab intervals, times |direction|) when they miss.
double intersection_length(const Cube& box, const Eigen::Vector3d& origin,
                           const Eigen::Vector3d& direction) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double t_lo = -kInf, t_hi = kInf;
    for (int a = 0; a < 3; ++a) {
        const double lo = box.min_corner[a], hi = lo + box.side;
        if (direction[a] == 0.0) {
            if (origin[a] < lo || origin[a] > hi) return -kInf;
            continue;
        }
        double t0 = (lo - origin[a]) / direction[a], t1 = (hi - origin[a]) / direction[a];
        if (t0 > t1) std::swap(t0, t1);
        t_lo = std::max(t_lo, t0);
        t_hi = std::min(t_hi, t1);
    }
    return (t_hi - t_lo) * direction.norm();
}

/// Midpoint parameter of the line's passage through the box (valid when it intersects).
double mid_parameter(const Cube& box, const Eigen::Vector3d& origin,
                     const Eigen::Vector3d& direction) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double t_lo = -kInf, t_hi = kInf;
    for (int a = 0; a < 3; ++a) {
        if (direction[a] == 0.0) continue;
        const double lo = box.min_corner[a], hi = lo + box.side;
        double t0 = (lo - origin[a]) / direction[a], t1 = (hi - origin[a]) / direction[a];
        if (t0 > t1) std::swap(t0, t1);
        t_lo = std::max(t_lo, t0);
        t_hi = std::min(t_hi, t1);
    }
    return 0.5 * (t_lo + t_hi);
}

struct Index3 {
    int x, y, z;
};

Index3 unpack(std::uint32_t index, int m) {
    const auto um = static_cast<std::uint32_t>(m);
    return {static_cast<int>(index % um), static_cast<int>((index / um) % um),
            static_cast<int>(index / (um * um))};
}

/// Checks one line against the per-cell oracle; returns the number of cells reported.
std::size_t check_line(const Cube& cube, int m, const Eigen::Vector3d& origin,
                       const Eigen::Vector3d& direction) {
    std::vector<std::uint32_t> cells;
    traverse_line(cube, m, origin, direction, cells);
    const double tolerance = 1e-9 * cube.side;
    const std::set<std::uint32_t> reported(cells.begin(), cells.end());
    EXPECT_EQ(reported.size(), cells.size()) << "a cell was reported twice";
    const auto total = static_cast<std::uint32_t>(m * m * m);
    for (std::uint32_t c = 0; c < total; ++c) {
        const double length = intersection_length(cube.cell(c, m), origin, direction);
        const bool is_reported = reported.count(c) > 0;
        if (length >= tolerance) {
            EXPECT_TRUE(is_reported) << "cell " << c << " of m = " << m
                                     << " is crossed over a length " << length << " but missing";
        } else if (length <= -tolerance) {
            EXPECT_FALSE(is_reported)
                << "cell " << c << " of m = " << m << " is missed by the line (gap " << -length
                << ") but reported";
        }
    }
    for (const std::uint32_t c : cells) EXPECT_LT(c, total);
    // Consecutive cells are face neighbours, and the walk goes monotonically along the line.
    for (std::size_t i = 1; i < cells.size(); ++i) {
        const Index3 a = unpack(cells[i - 1], m), b = unpack(cells[i], m);
        const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y), dz = std::abs(a.z - b.z);
        EXPECT_EQ(dx + dy + dz, 1)
            << "cells " << cells[i - 1] << " and " << cells[i] << " are not face neighbours";
        EXPECT_EQ(std::max({dx, dy, dz}), 1);
    }
    if (cells.size() >= 2) {
        std::vector<double> t;
        for (const std::uint32_t c : cells)
            t.push_back(mid_parameter(cube.cell(c, m), origin, direction));
        const bool increasing = std::is_sorted(t.begin(), t.end());
        const bool decreasing = std::is_sorted(t.rbegin(), t.rend());
        EXPECT_TRUE(increasing || decreasing) << "cells are not in order along the line";
    }
    return cells.size();
}

TEST(CubeCell, IndexIsZMajorThenYThenX) {
    const Cube cube{Eigen::Vector3d(-1.0, 2.0, 0.5), 3.0};
    const int m = 3;
    for (int iz = 0; iz < m; ++iz) {
        for (int iy = 0; iy < m; ++iy) {
            for (int ix = 0; ix < m; ++ix) {
                const auto index = static_cast<std::uint32_t>((iz * m + iy) * m + ix);
                const Cube c = cube.cell(index, m);
                EXPECT_DOUBLE_EQ(c.side, 1.0);
                EXPECT_DOUBLE_EQ(c.min_corner.x(), -1.0 + ix);
                EXPECT_DOUBLE_EQ(c.min_corner.y(), 2.0 + iy);
                EXPECT_DOUBLE_EQ(c.min_corner.z(), 0.5 + iz);
            }
        }
    }
}

TEST(CubeCell, CellsTileTheCube) {
    const Cube cube{Eigen::Vector3d(0.25, -0.5, 1.0), 0.7};
    for (const int m : {2, 10, 17}) {
        const auto total = static_cast<std::uint32_t>(m * m * m);
        double volume = 0.0;
        for (std::uint32_t c = 0; c < total; ++c) {
            const Cube cell = cube.cell(c, m);
            EXPECT_NEAR(cell.side, cube.side / m, 1e-15);
            for (int a = 0; a < 3; ++a) {
                EXPECT_GE(cell.min_corner[a], cube.min_corner[a] - 1e-12);
                EXPECT_LE(cell.min_corner[a] + cell.side, cube.min_corner[a] + cube.side + 1e-12);
            }
            volume += std::pow(cell.side, 3);
        }
        EXPECT_NEAR(volume, std::pow(cube.side, 3), 1e-12);
        // The last cell's far corner is the cube's far corner.
        const Cube last = cube.cell(total - 1, m);
        EXPECT_TRUE((last.min_corner + Eigen::Vector3d::Constant(last.side))
                        .isApprox(cube.min_corner + Eigen::Vector3d::Constant(cube.side), 1e-12));
    }
}

TEST(TraverseLine, RandomLinesReportExactlyThePenetratedCells) {
    std::mt19937_64 rng(20240601);
    int lines_hitting = 0;
    for (const int m : {2, 3, 10, 17}) {
        for (int trial = 0; trial < 400; ++trial) {
            const Cube cube{
                Eigen::Vector3d(uniform(rng, -5, 5), uniform(rng, -5, 5), uniform(rng, -5, 5)),
                uniform(rng, 0.01, 10.0)};
            // Origins inside the cube for half the lines, up to 2 sides away for the others.
            const double spread = trial % 2 == 0 ? 0.0 : 2.0;
            Eigen::Vector3d origin;
            for (int a = 0; a < 3; ++a)
                origin[a] = cube.min_corner[a] + cube.side * uniform(rng, -spread, 1.0 + spread);
            const Eigen::Vector3d direction = uniform(rng, 0.1, 10.0) * random_unit(rng);
            if (check_line(cube, m, origin, direction) > 0) ++lines_hitting;
        }
    }
    // The generator must produce enough lines through the cube for the test to mean something.
    EXPECT_GT(lines_hitting, 800);
}

TEST(TraverseLine, LinesThroughGridVerticesCoverThePenetratedCells) {
    // Entry points exactly on grid planes (the "entering through a cell's top face" branch): the
    // origin is a grid vertex, so the line passes through a corner shared by 8 cells.
    std::mt19937_64 rng(99);
    for (const int m : {2, 3, 10, 17}) {
        const Cube cube{Eigen::Vector3d(-1.0, 0.0, 3.0), 0.25 * m};
        const double h = cube.side / m;
        for (int trial = 0; trial < 100; ++trial) {
            const Eigen::Vector3d origin =
                cube.min_corner + h * Eigen::Vector3d(static_cast<double>(rng() % (m + 1)),
                                                      static_cast<double>(rng() % (m + 1)),
                                                      static_cast<double>(rng() % (m + 1)));
            check_line(cube, m, origin, random_unit(rng));
        }
    }
}

TEST(TraverseLine, ReportsCellsOnBothSidesOfTheOrigin) {
    // The origin in the middle of the cube: the full line is walked (all m cells of the column,
    // in order of increasing t), not just the half line t >= 0.
    const Cube cube{Eigen::Vector3d::Zero(), 1.0};
    const int m = 10;
    std::vector<std::uint32_t> cells;
    traverse_line(cube, m, Eigen::Vector3d(0.55, 0.55, 0.55), Eigen::Vector3d(0.0, 0.0, 1.0),
                  cells);
    ASSERT_EQ(cells.size(), 10u);
    std::vector<std::uint32_t> expected;
    for (std::uint32_t iz = 0; iz < 10; ++iz) expected.push_back((iz * 10 + 5) * 10 + 5);
    EXPECT_EQ(cells, expected);
}

TEST(TraverseLine, AxisParallelLineReportsOneColumn) {
    std::mt19937_64 rng(77);
    const Cube cube{Eigen::Vector3d(-0.3, 0.1, 2.0), 1.7};
    for (const int m : {2, 3, 10, 17}) {
        const double h = cube.side / m;
        for (int trial = 0; trial < 20; ++trial) {
            const int ix = static_cast<int>(rng() % static_cast<unsigned>(m));
            const int iy = static_cast<int>(rng() % static_cast<unsigned>(m));
            // Strictly inside the column's cross-section, origin anywhere along z (even outside).
            const Eigen::Vector3d origin(cube.min_corner.x() + (ix + uniform(rng, 0.05, 0.95)) * h,
                                         cube.min_corner.y() + (iy + uniform(rng, 0.05, 0.95)) * h,
                                         cube.min_corner.z() + cube.side * uniform(rng, -3, 4));
            for (const double sign : {1.0, -1.0}) {
                std::vector<std::uint32_t> cells;
                traverse_line(cube, m, origin, Eigen::Vector3d(0.0, 0.0, sign * 0.3), cells);
                ASSERT_EQ(cells.size(), static_cast<std::size_t>(m));
                std::set<std::uint32_t> got(cells.begin(), cells.end()), expected;
                for (int iz = 0; iz < m; ++iz)
                    expected.insert(static_cast<std::uint32_t>((iz * m + iy) * m + ix));
                EXPECT_EQ(got, expected);
                check_line(cube, m, origin, Eigen::Vector3d(0.0, 0.0, sign * 0.3));
            }
        }
    }
}

TEST(TraverseLine, AxisParallelLinesAlongXAndY) {
    const Cube cube{Eigen::Vector3d::Zero(), 2.0};
    const int m = 4;
    std::vector<std::uint32_t> cells;
    traverse_line(cube, m, Eigen::Vector3d(7.0, 0.75, 1.25), Eigen::Vector3d(-1.0, 0.0, 0.0),
                  cells);
    EXPECT_EQ(cells, (std::vector<std::uint32_t>{(2 * 4 + 1) * 4 + 3, (2 * 4 + 1) * 4 + 2,
                                                 (2 * 4 + 1) * 4 + 1, (2 * 4 + 1) * 4 + 0}));
    cells.clear();
    traverse_line(cube, m, Eigen::Vector3d(0.25, -3.0, 1.75), Eigen::Vector3d(0.0, 2.0, 0.0),
                  cells);
    EXPECT_EQ(cells, (std::vector<std::uint32_t>{(3 * 4 + 0) * 4, (3 * 4 + 1) * 4, (3 * 4 + 2) * 4,
                                                 (3 * 4 + 3) * 4}));
}

TEST(TraverseLine, LineMissingTheCubeReportsNothing) {
    std::mt19937_64 rng(5);
    const Cube cube{Eigen::Vector3d(1.0, 1.0, 1.0), 2.0};
    for (const int m : {2, 3, 10, 17}) {
        std::vector<std::uint32_t> cells;
        // Parallel to a face, outside the slab.
        traverse_line(cube, m, Eigen::Vector3d(0.5, 2.0, 2.0), Eigen::Vector3d(0.0, 1.0, 1.0),
                      cells);
        EXPECT_TRUE(cells.empty());
        // Skew lines passing beside the cube: origin far out, direction orthogonal to the offset.
        for (int trial = 0; trial < 50; ++trial) {
            const Eigen::Vector3d centre = cube.min_corner + Eigen::Vector3d::Constant(1.0);
            const Eigen::Vector3d offset = random_unit(rng);
            Eigen::Vector3d direction = random_unit(rng);
            direction -= direction.dot(offset) * offset;
            if (direction.norm() < 0.1) continue;
            // Distance 2 > half diagonal sqrt(3) from the centre: the line cannot touch the cube.
            const Eigen::Vector3d origin = centre + 2.0 * offset + uniform(rng, -5, 5) * direction;
            traverse_line(cube, m, origin, direction, cells);
            EXPECT_TRUE(cells.empty());
        }
    }
}

TEST(TraverseLine, AppendsToTheOutputVector) {
    const Cube cube{Eigen::Vector3d::Zero(), 1.0};
    std::vector<std::uint32_t> cells{123456u};
    traverse_line(cube, 2, Eigen::Vector3d(0.25, 0.25, 0.5), Eigen::Vector3d(0.0, 0.0, 1.0), cells);
    EXPECT_EQ(cells, (std::vector<std::uint32_t>{123456u, 0u, 4u}));
}

}  // namespace
}  // namespace fcgrasp
