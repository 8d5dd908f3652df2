#include <gtest/gtest.h>

#include <cmath>

#include "geometry/render_depth.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

CameraIntrinsics small_camera(double focal_px) {
    CameraIntrinsics k;
    k.fx = focal_px;
    k.fy = focal_px;
    k.cx = 32.0;
    k.cy = 24.0;
    k.width = 64;
    k.height = 48;
    return k;
}

// The square |x|, |y| <= half_size in the plane z = z_m (two triangles).
TriangleMesh plane_z(double z_m, double half_size_m) {
    TriangleMesh mesh;
    const double h = half_size_m;
    mesh.vertices = {{-h, -h, z_m}, {h, -h, z_m}, {h, h, z_m}, {-h, h, z_m}};
    mesh.faces = {{0, 1, 2}, {0, 2, 3}};
    return mesh;
}

// A latitude/longitude sphere with vertices at the poles (±z), so the ray along the axis hits a
// vertex and its depth is exact.
TriangleMesh uv_sphere(const Eigen::Vector3d& centre_m, double radius_m, int rings, int segments) {
    TriangleMesh mesh;
    mesh.vertices.push_back(centre_m + Eigen::Vector3d(0, 0, -radius_m));
    for (int r = 1; r < rings; ++r) {
        const double theta = M_PI * r / rings;
        for (int s = 0; s < segments; ++s) {
            const double phi = 2.0 * M_PI * s / segments;
            mesh.vertices.push_back(centre_m +
                                    radius_m * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                               std::sin(theta) * std::sin(phi),
                                                               -std::cos(theta)));
        }
    }
    mesh.vertices.push_back(centre_m + Eigen::Vector3d(0, 0, radius_m));
    const auto ring = [&](int r, int s) {
        return static_cast<std::uint32_t>(1 + (r - 1) * segments + (s % segments));
    };
    const auto top = static_cast<std::uint32_t>(mesh.vertices.size() - 1);
    for (int s = 0; s < segments; ++s) {
        mesh.faces.push_back({0, ring(1, s + 1), ring(1, s)});
        for (int r = 1; r + 1 < rings; ++r) {
            mesh.faces.push_back({ring(r, s), ring(r, s + 1), ring(r + 1, s + 1)});
            mesh.faces.push_back({ring(r, s), ring(r + 1, s + 1), ring(r + 1, s)});
        }
        mesh.faces.push_back({ring(rings - 1, s), ring(rings - 1, s + 1), top});
    }
    return mesh;
}

TEST(RenderDepth, FrontoParallelPlaneHasDepthOneEverywhere) {
    const CameraIntrinsics k = small_camera(50.0);
    const std::vector<float> depth =
        render_depth(plane_z(1.0, 2.0), k, Eigen::Isometry3d::Identity());
    ASSERT_EQ(depth.size(), static_cast<std::size_t>(k.width * k.height));
    for (const float d : depth) EXPECT_NEAR(d, 1.0f, 1e-6f);
}

TEST(RenderDepth, CameraPoseMapsCameraToWorld) {
    const CameraIntrinsics k = small_camera(50.0);
    // Two metres behind the plane: depth 2.
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    T_world_camera.translation() = Eigen::Vector3d(0.1, -0.2, -1.0);
    for (const float d : render_depth(plane_z(1.0, 5.0), k, T_world_camera)) {
        EXPECT_NEAR(d, 2.0f, 1e-6f);
    }
    // Above the plane looking down (camera z = world −z): depth 0.5; looking up: nothing.
    T_world_camera.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T_world_camera.translation() = Eigen::Vector3d(0, 0, 1.5);
    for (const float d : render_depth(plane_z(1.0, 5.0), k, T_world_camera)) {
        EXPECT_NEAR(d, 0.5f, 1e-6f);
    }
    T_world_camera.translation() = Eigen::Vector3d(0, 0, 0.5);
    for (const float d : render_depth(plane_z(1.0, 5.0), k, T_world_camera)) EXPECT_EQ(d, 0.0f);
}

TEST(RenderDepth, SphereDepthAtTheCentrePixelAndEmptyCorners) {
    const CameraIntrinsics k = small_camera(200.0);
    const double radius = 0.1;
    const std::vector<float> depth =
        render_depth(uv_sphere({0, 0, 1}, radius, 48, 96), k, Eigen::Isometry3d::Identity());
    const auto at = [&](std::uint32_t u, std::uint32_t v) { return depth[v * k.width + u]; };
    EXPECT_NEAR(at(32, 24), 0.9f, 1e-6f);
    EXPECT_EQ(at(0, 0), 0.0f);
    EXPECT_EQ(at(k.width - 1, 0), 0.0f);
    EXPECT_EQ(at(0, k.height - 1), 0.0f);
    EXPECT_EQ(at(k.width - 1, k.height - 1), 0.0f);

    // Every pixel against the analytic sphere: the ray ((u − cx)/fx, (v − cy)/fy, 1) meets
    // |t·d − c| = r at the smaller root; facets lie inside the sphere, so depth >= the exact one.
    const Eigen::Vector3d c(0, 0, 1);
    int hits = 0, expected_hits = 0;
    for (std::uint32_t v = 0; v < k.height; ++v) {
        for (std::uint32_t u = 0; u < k.width; ++u) {
            const Eigen::Vector3d d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
            const double b = d.dot(c),
                         disc = b * b - d.squaredNorm() * (c.squaredNorm() - radius * radius);
            const float got = at(u, v);
            if (got > 0.0f) ++hits;
            if (disc <= 0.0) {
                EXPECT_EQ(got, 0.0f) << u << ", " << v;
                continue;
            }
            ++expected_hits;
            const double t = (b - std::sqrt(disc)) / d.squaredNorm();
            if (got > 0.0f) {
                EXPECT_GE(got, t - 1e-6);
                EXPECT_LE(got, t + 2e-3);  // facet sag of a 48 × 96 sphere of radius 0.1 m
            }
        }
    }
    EXPECT_NEAR(hits, expected_hits, 0.03 * expected_hits);
}

TEST(RenderDepth, BadIntrinsicsAreRejected) {
    CameraIntrinsics k = small_camera(50.0);
    k.fx = 0.0;
    try {
        (void)render_depth(plane_z(1.0, 1.0), k, Eigen::Isometry3d::Identity());
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "render_depth");
        EXPECT_EQ(e.message(), "fx = 0.000000 must be > 0");
    }
    k = small_camera(50.0);
    k.width = 0;
    EXPECT_THROW((void)render_depth(plane_z(1.0, 1.0), k, Eigen::Isometry3d::Identity()),
                 InputError);
}

}  // namespace
}  // namespace fcgrasp
