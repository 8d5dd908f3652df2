#include "geometry/table_scene.hpp"

#include <cmath>
#include <limits>

#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

void add_quad(TriangleMesh& m, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
              const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
    const auto i = static_cast<std::uint32_t>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c, d});
    m.faces.push_back({i, i + 1, i + 2});
    m.faces.push_back({i, i + 2, i + 3});
}

/// The closed surface of revolution about z of a profile (r, z) from the axis at the bottom to the
/// axis at the top, in order, counter-clockwise seen from +y on the x > 0 side (outward winding).
TriangleMesh revolve(const std::vector<Eigen::Vector2d>& profile, int sides) {
    if (sides < 3)
        throw InputError("table_scene", "sides = " + std::to_string(sides) + " must be >= 3");
    TriangleMesh m;
    const auto n = static_cast<std::uint32_t>(sides);
    const auto rows = static_cast<std::uint32_t>(profile.size());
    for (const Eigen::Vector2d& q : profile)
        for (std::uint32_t s = 0; s < n; ++s) {
            const double a = 2.0 * kPi * s / n;
            m.vertices.emplace_back(q.x() * std::cos(a), q.x() * std::sin(a), q.y());
        }
    for (std::uint32_t r = 0; r + 1 < rows; ++r)
        for (std::uint32_t s = 0; s < n; ++s) {
            const std::uint32_t i00 = r * n + s, i01 = r * n + (s + 1) % n;
            const std::uint32_t i10 = (r + 1) * n + s, i11 = (r + 1) * n + (s + 1) % n;
            // Rows on the axis give zero-area triangles: left out.
            if (profile[r].x() > 0.0) m.faces.push_back({i00, i01, i11});
            if (profile[r + 1].x() > 0.0) m.faces.push_back({i00, i11, i10});
        }
    return m;
}

}  // namespace

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
    const Eigen::Vector3d forward = (target - eye).normalized();
    const Eigen::Vector3d up =
        std::abs(forward.z()) > 0.99 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d right = forward.cross(up).normalized();
    const Eigen::Vector3d down = forward.cross(right);
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    T_world_camera.linear().col(0) = right;
    T_world_camera.linear().col(1) = down;
    T_world_camera.linear().col(2) = forward;
    T_world_camera.translation() = eye;
    return T_world_camera;
}

TriangleMesh box_mesh(const Eigen::Vector3d& size, double yaw) {
    TriangleMesh m;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto at = [&](double sx, double sy, double sz) -> Eigen::Vector3d {
        return R * Eigen::Vector3d(sx * size.x() / 2, sy * size.y() / 2, (sz + 1) * size.z() / 2);
    };
    add_quad(m, at(-1, -1, -1), at(-1, 1, -1), at(1, 1, -1), at(1, -1, -1));  // bottom
    add_quad(m, at(-1, -1, 1), at(1, -1, 1), at(1, 1, 1), at(-1, 1, 1));      // top
    add_quad(m, at(-1, -1, -1), at(1, -1, -1), at(1, -1, 1), at(-1, -1, 1));  // -y
    add_quad(m, at(1, 1, -1), at(-1, 1, -1), at(-1, 1, 1), at(1, 1, 1));      // +y
    add_quad(m, at(1, -1, -1), at(1, 1, -1), at(1, 1, 1), at(1, -1, 1));      // +x
    add_quad(m, at(-1, 1, -1), at(-1, -1, -1), at(-1, -1, 1), at(-1, 1, 1));  // -x
    return m;
}

TriangleMesh cylinder_mesh(double radius, double height, int sides) {
    return revolve({{0, 0}, {radius, 0}, {radius, height}, {0, height}}, sides);
}

TriangleMesh bowl_mesh(double radius, double height, double wall, int sides) {
    // Outer wall from the foot up to the rim, then the inner wall down to the inner bottom.
    std::vector<Eigen::Vector2d> profile{{0, 0}};
    const double foot = 0.45 * radius;
    const int steps = 12;
    for (int i = 0; i <= steps;
         ++i) {  // outer: a quarter ellipse from (foot, 0) to (radius, height)
        const double t = 0.5 * kPi * i / steps;
        profile.emplace_back(foot + (radius - foot) * std::sin(t), height * (1.0 - std::cos(t)));
    }
    const double inner_r = radius - wall, inner_foot = foot - wall;
    for (int i = steps; i >= 0; --i) {  // inner: the same curve, `wall` inside
        const double t = 0.5 * kPi * i / steps;
        profile.emplace_back(inner_foot + (inner_r - inner_foot) * std::sin(t),
                             wall + (height - wall) * (1.0 - std::cos(t)));
    }
    profile.emplace_back(0, wall);
    return revolve(profile, sides);
}

TableScene stand_on_table(const TriangleMesh& object, double table_half_size) {
    if (object.vertices.empty()) throw InputError("table_scene", "the mesh has no vertices");
    Eigen::Vector3d lo = object.vertices.front(), hi = lo;
    for (const Eigen::Vector3d& p : object.vertices) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    TableScene scene;
    scene.offset = Eigen::Vector3d(-(lo.x() + hi.x()) / 2, -(lo.y() + hi.y()) / 2, -lo.z());
    scene.height = hi.z() - lo.z();
    scene.object = object;
    for (Eigen::Vector3d& p : scene.object.vertices) p += scene.offset;
    scene.with_table = scene.object;
    const double s = table_half_size;
    add_quad(scene.with_table, {-s, -s, 0}, {s, -s, 0}, {s, s, 0}, {-s, s, 0});
    return scene;
}

std::vector<Eigen::Isometry3d> table_cameras(int views, double distance, double height,
                                             double target_height, double azimuth0_rad) {
    std::vector<Eigen::Isometry3d> out;
    for (int i = 0; i < views; ++i) {
        const double a = azimuth0_rad + 2.0 * kPi * i / views;
        out.push_back(look_at({distance * std::cos(a), distance * std::sin(a), height},
                              {0, 0, target_height}));
    }
    return out;
}

Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

MeshPoint nearest_on_mesh(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
    MeshPoint best;
    double best2 = std::numeric_limits<double>::infinity();
    for (const auto& f : mesh.faces) {
        const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                              &c = mesh.vertices[f[2]];
        const Eigen::Vector3d n = (b - a).cross(c - a);
        if (!(n.norm() > 0.0)) continue;
        const Eigen::Vector3d q = closest_on_triangle(p, a, b, c);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best2) {
            best2 = d2;
            best.position = q;
            best.inward_normal = -n.normalized();
        }
    }
    best.distance = std::sqrt(best2);
    return best;
}

}  // namespace fcgrasp
