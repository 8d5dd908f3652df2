// Obstacles: what the hand must not penetrate. Points go into a dense uniform grid (cells of
// 5 mm, stored CSR-style: the points sorted by cell plus one start index per cell), so a box or
// sphere query visits only the cells its bounding box overlaps, clipped to the points' bounding
// box; no hashing, no allocation per query. Triangles go into a second uniform grid by their
// bounding boxes (each triangle listed in every cell its box overlaps); a query gathers the
// triangles of the cells its bounding box overlaps (sorted, deduplicated), culls them by bounding
// box and tests them exactly (separating axes, Akenine-Möller 2001, stopping at the first axis
// whose gap is at least the running minimum or the caller's limit; closest point, Ericson 2005
// §5.1.5). For the solver's penalty terms (detail::obstacle_samples) the triangles are also
// sampled once: their vertices plus, for triangles with an edge longer than kSample, barycentric
// grid points at most kSample apart, in a third (point) grid.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "geometry/table_scene.hpp"  // closest_on_triangle (Ericson, RTCD §5.1.5)
#include "hand/hand.hpp"

namespace fcgrasp::hand {

namespace {

constexpr double kSample = 0.0025;  // triangle surface samples' spacing (penalty terms), metres

// The grid cell range [i0, i1] covering [a, b] on one axis, clipped; false when empty.
inline bool cell_range(double a, double b, double lo, double inv, int n, int& i0, int& i1) {
    i0 = static_cast<int>(std::floor((a - lo) * inv));
    i1 = static_cast<int>(std::floor((b - lo) * inv));
    if (i1 < 0 || i0 >= n) return false;
    i0 = std::max(i0, 0);
    i1 = std::min(i1, n - 1);
    return true;
}

// A uniform grid over a bounding box: cells of `cell` metres (coarser if it would pass 8M cells).
struct Grid {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero();
    double cell = 0.005, inv_cell = 200.0;
    int nx = 0, ny = 0, nz = 0;
    void cover(const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi, double c) {
        const Eigen::Vector3d ext = bhi - blo;
        while ((std::floor(ext.x() / c) + 1) * (std::floor(ext.y() / c) + 1) *
                   (std::floor(ext.z() / c) + 1) >
               8e6)
            c *= 1.25;
        cell = c;
        inv_cell = 1.0 / c;
        lo = blo;
        nx = static_cast<int>(std::floor(ext.x() / c)) + 1;
        ny = static_cast<int>(std::floor(ext.y() / c)) + 1;
        nz = static_cast<int>(std::floor(ext.z() / c)) + 1;
    }
    std::size_t cells() const { return static_cast<std::size_t>(nx) * ny * nz; }
    int clampi(double v, int n) const {
        return std::min(std::max(static_cast<int>(std::floor(v)), 0), n - 1);
    }
    bool range(const Eigen::Vector3d& a, const Eigen::Vector3d& b, int r[6]) const {
        return nx > 0 && cell_range(a.x(), b.x(), lo.x(), inv_cell, nx, r[0], r[1]) &&
               cell_range(a.y(), b.y(), lo.y(), inv_cell, ny, r[2], r[3]) &&
               cell_range(a.z(), b.z(), lo.z(), inv_cell, nz, r[4], r[5]);
    }
};

// Points sorted by grid cell (CSR).
struct PointGrid {
    Grid g;
    std::vector<Eigen::Vector3d> points;  // sorted by cell
    std::vector<std::uint32_t> start;     // cell c's points: [start[c], start[c+1])
    void build(const std::vector<Eigen::Vector3d>& raw) {
        if (raw.empty()) return;
        Eigen::Vector3d lo = raw[0], hi = raw[0];
        for (const auto& p : raw) {
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        // 5 mm cells (about a fingertip radius / 2).
        g.cover(lo, hi, 0.005);
        const std::size_t ncell = g.cells();
        std::vector<std::uint32_t> id(raw.size());
        start.assign(ncell + 1, 0);
        for (std::size_t i = 0; i < raw.size(); ++i) {
            const Eigen::Vector3d r = (raw[i] - lo) * g.inv_cell;
            const int ix = std::min(static_cast<int>(r.x()), g.nx - 1);
            const int iy = std::min(static_cast<int>(r.y()), g.ny - 1);
            const int iz = std::min(static_cast<int>(r.z()), g.nz - 1);
            id[i] =
                static_cast<std::uint32_t>((static_cast<std::size_t>(iz) * g.ny + iy) * g.nx + ix);
            ++start[id[i] + 1];
        }
        for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        points.resize(raw.size());
        for (std::size_t i = 0; i < raw.size(); ++i) points[fill[id[i]]++] = raw[i];
    }
    // f(point) for every point in the cells overlapping [a, b].
    template <class F>
    void visit(const Eigen::Vector3d& a, const Eigen::Vector3d& b, F&& f) const {
        int r[6];
        if (points.empty() || !g.range(a, b, r)) return;
        for (int iz = r[4]; iz <= r[5]; ++iz)
            for (int iy = r[2]; iy <= r[3]; ++iy) {
                const std::size_t row = (static_cast<std::size_t>(iz) * g.ny + iy) * g.nx;
                const std::uint32_t s0 = start[row + r[0]], s1 = start[row + r[1] + 1];
                for (std::uint32_t i = s0; i < s1; ++i) f(points[i]);
            }
    }
};

}  // namespace

struct Obstacles::Impl {
    std::vector<Eigen::Vector3d> raw;      // while building
    std::vector<Eigen::Vector3d> sampled;  // while building: the triangles' samples
    PointGrid pts, samples;
    struct Tri {
        Eigen::Vector3d a, b, c, lo, hi;
    };
    std::vector<Tri> tris;
    Grid tg;                            // the triangles' grid
    std::vector<std::uint32_t> tstart;  // cell c's triangles: tid[tstart[c] .. tstart[c+1])
    std::vector<std::uint32_t> tid;
    bool has_table = false;
    Eigen::Vector4d table = Eigen::Vector4d::Zero();

    // The indices of the triangles whose bounding boxes overlap [a, b] (sorted, unique), in a
    // per-thread buffer.
    const std::vector<std::uint32_t>& tris_near(const Eigen::Vector3d& a,
                                                const Eigen::Vector3d& b) const {
        thread_local std::vector<std::uint32_t> out;
        out.clear();
        int r[6];
        if (tris.empty() || !tg.range(a, b, r)) return out;
        for (int iz = r[4]; iz <= r[5]; ++iz)
            for (int iy = r[2]; iy <= r[3]; ++iy)
                for (int ix = r[0]; ix <= r[1]; ++ix) {
                    const std::size_t c = (static_cast<std::size_t>(iz) * tg.ny + iy) * tg.nx + ix;
                    for (std::uint32_t k = tstart[c]; k < tstart[c + 1]; ++k) {
                        const Tri& t = tris[tid[k]];
                        if ((t.lo.array() > b.array()).any() || (t.hi.array() < a.array()).any())
                            continue;
                        out.push_back(tid[k]);
                    }
                }
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    }
};

namespace {

// Box–triangle by the 13 separating axes (Akenine-Möller, "Fast 3D triangle-box overlap
// testing", 2001): per axis L the gap s = max(tmin − rb, −rb − tmax) between the triangle's and
// the box's projections. max_L s > 0: separated, and max_L s is a lower bound of the distance
// (exact when a face axis separates); max_L s <= 0: they intersect, and −max_L s is the
// penetration depth (the least overlap over the axes: for convex polytopes the minimum
// translation distance lies along one of them).
double box_triangle_gap(const Eigen::Matrix3d& R, const Eigen::Vector3d& c,
                        const Eigen::Vector3d& half, const Eigen::Vector3d& a0,
                        const Eigen::Vector3d& b0, const Eigen::Vector3d& c0, double stop) {
    // In the box frame.
    const Eigen::Vector3d v[3] = {R.transpose() * (a0 - c), R.transpose() * (b0 - c),
                                  R.transpose() * (c0 - c)};
    const Eigen::Vector3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
    double gap = -std::numeric_limits<double>::infinity();
    auto axis = [&](Eigen::Vector3d L) {
        const double len = L.norm();
        if (len < 1e-12) return;
        L /= len;
        const double p0 = L.dot(v[0]), p1 = L.dot(v[1]), p2 = L.dot(v[2]);
        const double tmin = std::min({p0, p1, p2}), tmax = std::max({p0, p1, p2});
        const double rb = half.dot(L.cwiseAbs());
        gap = std::max(gap, std::max(tmin - rb, -rb - tmax));
    };
    // Early exit: once gap >= stop the caller's minimum cannot improve (gap only grows).
    for (int k = 0; k < 3; ++k) {
        axis(Eigen::Vector3d::Unit(k));
        if (gap >= stop) return gap;
    }
    axis(e[0].cross(e[1]));
    if (gap >= stop) return gap;
    for (int k = 0; k < 3; ++k)
        for (int m = 0; m < 3; ++m) {
            axis(Eigen::Vector3d::Unit(k).cross(e[m]));
            if (gap >= stop) return gap;
        }
    return gap;
}

}  // namespace

void Obstacles::add_points(const std::vector<Eigen::Vector3d>& points) {
    if (!building_) building_ = std::make_shared<Impl>();
    building_->raw.insert(building_->raw.end(), points.begin(), points.end());
}

void Obstacles::add_triangles(const std::vector<Eigen::Vector3d>& vertices,
                              const std::vector<std::array<std::uint32_t, 3>>& triangles) {
    if (!building_) building_ = std::make_shared<Impl>();
    std::vector<char> used(vertices.size(), 0);
    for (const auto& t : triangles) {
        if (t[0] >= vertices.size() || t[1] >= vertices.size() || t[2] >= vertices.size())
            throw std::out_of_range("Obstacles::add_triangles: a vertex index is out of range");
        Impl::Tri tri{vertices[t[0]], vertices[t[1]], vertices[t[2]], {}, {}};
        tri.lo = tri.a.cwiseMin(tri.b).cwiseMin(tri.c);
        tri.hi = tri.a.cwiseMax(tri.b).cwiseMax(tri.c);
        building_->tris.push_back(tri);
        // Samples: the vertices once, interior points of long triangles.
        for (int k = 0; k < 3; ++k)
            if (!used[t[k]]) {
                used[t[k]] = 1;
                building_->sampled.push_back(vertices[t[k]]);
            }
        const double longest =
            std::max({(tri.b - tri.a).norm(), (tri.c - tri.b).norm(), (tri.a - tri.c).norm()});
        if (!(longest > kSample)) continue;
        const int n = static_cast<int>(std::min(std::ceil(longest / kSample), 200.0));
        for (int i = 0; i <= n; ++i)
            for (int j = 0; i + j <= n; ++j) {
                if ((i == 0 && j == 0) || (i == n && j == 0) || (i == 0 && j == n)) continue;
                building_->sampled.push_back(tri.a + (tri.b - tri.a) * (double(i) / n) +
                                             (tri.c - tri.a) * (double(j) / n));
            }
    }
}

void Obstacles::set_table(const Eigen::Vector4d& plane) {
    if (!building_) building_ = std::make_shared<Impl>();
    const double len = plane.head<3>().norm();
    building_->has_table = len > 0;
    building_->table = len > 0 ? Eigen::Vector4d(plane / len) : plane;
}

void Obstacles::finish() {
    if (!building_) building_ = std::make_shared<Impl>();
    Impl& b = *building_;
    b.pts.build(b.raw);
    b.raw.clear();
    b.raw.shrink_to_fit();
    b.samples.build(b.sampled);
    b.sampled.clear();
    b.sampled.shrink_to_fit();
    if (!b.tris.empty()) {
        Eigen::Vector3d lo = b.tris[0].lo, hi = b.tris[0].hi;
        double ext = 0;
        for (const auto& t : b.tris) {
            lo = lo.cwiseMin(t.lo);
            hi = hi.cwiseMax(t.hi);
            ext += (t.hi - t.lo).maxCoeff();
        }
        // Cells of 5 mm or the mean triangle extent, whichever is larger.
        b.tg.cover(lo, hi, std::max(0.005, ext / b.tris.size()));
        const std::size_t ncell = b.tg.cells();
        b.tstart.assign(ncell + 1, 0);
        auto each_cell = [&](const Impl::Tri& t, auto&& f) {
            const Eigen::Vector3d r0 = (t.lo - b.tg.lo) * b.tg.inv_cell;
            const Eigen::Vector3d r1 = (t.hi - b.tg.lo) * b.tg.inv_cell;
            const int x0 = b.tg.clampi(r0.x(), b.tg.nx), x1 = b.tg.clampi(r1.x(), b.tg.nx);
            const int y0 = b.tg.clampi(r0.y(), b.tg.ny), y1 = b.tg.clampi(r1.y(), b.tg.ny);
            const int z0 = b.tg.clampi(r0.z(), b.tg.nz), z1 = b.tg.clampi(r1.z(), b.tg.nz);
            for (int iz = z0; iz <= z1; ++iz)
                for (int iy = y0; iy <= y1; ++iy)
                    for (int ix = x0; ix <= x1; ++ix)
                        f((static_cast<std::size_t>(iz) * b.tg.ny + iy) * b.tg.nx + ix);
        };
        for (const auto& t : b.tris) each_cell(t, [&](std::size_t c) { ++b.tstart[c + 1]; });
        for (std::size_t c = 0; c < ncell; ++c) b.tstart[c + 1] += b.tstart[c];
        b.tid.resize(b.tstart[ncell]);
        std::vector<std::uint32_t> fill(b.tstart.begin(), b.tstart.end() - 1);
        for (std::uint32_t i = 0; i < b.tris.size(); ++i)
            each_cell(b.tris[i], [&](std::size_t c) { b.tid[fill[c]++] = i; });
    }
    impl_ = building_;
    building_.reset();
}

double Obstacles::box_clearance(const Eigen::Isometry3d& pose, const Eigen::Vector3d& size,
                                double limit) const {
    if (building_ && !impl_) throw std::logic_error("Obstacles: call finish() before queries");
    static const Impl kEmpty;
    const Impl& o = impl_ ? *impl_ : kEmpty;
    const Eigen::Matrix3d R = pose.linear();
    const Eigen::Vector3d c = pose.translation(), half = 0.5 * size;
    double best = limit;
    if (o.has_table) {
        // The lowest corner's signed distance to the plane.
        const Eigen::Vector3d nl = R.transpose() * o.table.head<3>();
        best = std::min(best, o.table.head<3>().dot(c) + o.table[3] - half.dot(nl.cwiseAbs()));
    }
    const double pad = std::max(limit, 0.0);
    const Eigen::Vector3d ext = R.cwiseAbs() * half + Eigen::Vector3d::Constant(pad);
    const Eigen::Vector3d blo = c - ext, bhi = c + ext;
    const Eigen::Matrix3d Rt = R.transpose();
    o.pts.visit(blo, bhi, [&](const Eigen::Vector3d& p) {
        const Eigen::Vector3d d = Rt * (p - c);
        const Eigen::Vector3d q = d.cwiseAbs() - half;
        const double v = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
        if (v < best) best = v;
    });
    if (!o.tris.empty())
        for (std::uint32_t i : o.tris_near(blo, bhi)) {
            const auto& t = o.tris[i];
            best = std::min(best, box_triangle_gap(R, c, half, t.a, t.b, t.c, best));
        }
    return std::min(best, limit);
}

double Obstacles::sphere_clearance(const Eigen::Vector3d& centre, double radius,
                                   double limit) const {
    if (building_ && !impl_) throw std::logic_error("Obstacles: call finish() before queries");
    static const Impl kEmpty;
    const Impl& o = impl_ ? *impl_ : kEmpty;
    double best = limit;
    if (o.has_table) best = std::min(best, o.table.head<3>().dot(centre) + o.table[3] - radius);
    const double reach = radius + std::max(limit, 0.0);
    const Eigen::Vector3d blo = centre.array() - reach, bhi = centre.array() + reach;
    {
        // Compare squared distances; one sqrt at the end.
        double best_sq = (best + radius) > 0 ? (best + radius) * (best + radius) : 0.0;
        bool found = false;
        o.pts.visit(blo, bhi, [&](const Eigen::Vector3d& p) {
            const double d2 = (p - centre).squaredNorm();
            if (d2 < best_sq) {
                best_sq = d2;
                found = true;
            }
        });
        if (found) best = std::min(best, std::sqrt(best_sq) - radius);
    }
    if (!o.tris.empty())
        for (std::uint32_t i : o.tris_near(blo, bhi)) {
            const auto& t = o.tris[i];
            best = std::min(best,
                            (closest_on_triangle(centre, t.a, t.b, t.c) - centre).norm() - radius);
        }
    return std::min(best, limit);
}

void detail::obstacle_samples(const Obstacles& obs, const Eigen::Vector3d& lo,
                              const Eigen::Vector3d& hi, std::vector<Eigen::Vector3d>& out) {
    if (!obs.impl_) return;
    const auto& o = *obs.impl_;
    auto keep = [&](const Eigen::Vector3d& p) {
        if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) out.push_back(p);
    };
    o.pts.visit(lo, hi, keep);
    o.samples.visit(lo, hi, keep);
}

bool detail::obstacle_table(const Obstacles& obs, Eigen::Vector4d& plane) {
    if (!obs.impl_ || !obs.impl_->has_table) return false;
    plane = obs.impl_->table;
    return true;
}

}  // namespace fcgrasp::hand
