#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "geometry/raycast_scene.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

using Faces = std::vector<std::array<std::uint32_t, 3>>;

// The unit cube [0, 1]³, counter-clockwise seen from outside (outward face normals).
void unit_cube(std::vector<Eigen::Vector3d>& vertices, Faces& faces) {
    vertices.clear();
    for (int i = 0; i < 8; ++i) vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    faces = {{0, 2, 1}, {1, 2, 3},   // z = 0
             {4, 5, 6}, {5, 7, 6},   // z = 1
             {0, 1, 4}, {1, 5, 4},   // y = 0
             {2, 6, 3}, {3, 6, 7},   // y = 1
             {0, 4, 2}, {2, 4, 6},   // x = 0
             {1, 3, 5}, {3, 7, 5}};  // x = 1
}

class CubeScene : public ::testing::Test {
  protected:
    void SetUp() override {
        std::vector<Eigen::Vector3d> vertices;
        Faces faces;
        unit_cube(vertices, faces);
        id_ = scene_.add_triangles(vertices, faces);
        scene_.commit();
    }
    RaycastScene scene_;
    std::uint32_t id_ = 0;
};

TEST_F(CubeScene, RayFromInsideHitsAtTheKnownDistanceWithTheOutwardNormal) {
    const RayHit hit = scene_.cast({0.5, 0.25, 0.75}, {1, 0, 0});
    ASSERT_TRUE(hit.hit());
    EXPECT_NEAR(hit.t, 0.5, 1e-6);
    EXPECT_EQ(hit.geometry_id, id_);
    EXPECT_TRUE(hit.primitive_id == 10 || hit.primitive_id == 11);
    EXPECT_NEAR((hit.normal - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);

    const RayHit down = scene_.cast({0.3, 0.6, 0.8}, {0, 0, -2});  // t in units of |direction|
    ASSERT_TRUE(down.hit());
    EXPECT_NEAR(down.t, 0.4, 1e-6);
    EXPECT_NEAR((down.normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
}

TEST_F(CubeScene, TFarAndTNearBoundTheHit) {
    EXPECT_FALSE(scene_.cast({0.5, 0.5, 0.5}, {1, 0, 0}, 0.0, 0.4).hit());
    const RayHit behind = scene_.cast({-1.0, 0.5, 0.5}, {1, 0, 0}, 1.5);  // skips x = 0
    ASSERT_TRUE(behind.hit());
    EXPECT_NEAR(behind.t, 2.0, 1e-6);
}

TEST_F(CubeScene, MissReportsInfinityAndInvalidIds) {
    const RayHit miss = scene_.cast({2, 2, 2}, {1, 0, 0});
    EXPECT_FALSE(miss.hit());
    EXPECT_TRUE(std::isinf(miss.t));
    EXPECT_EQ(miss.geometry_id, RayHit::kInvalidId);
    EXPECT_EQ(miss.primitive_id, RayHit::kInvalidId);
}

TEST_F(CubeScene, ParityIsOddFromInsideAndEvenFromOutside) {
    const Eigen::Vector3d inside(0.4, 0.55, 0.45);
    const Eigen::Vector3d outside(1.7, -0.3, 0.6);
    const std::vector<Eigen::Vector3d> directions = {
        {1, 0, 0}, {0.3, 0.5, 0.81}, {-0.7, 0.2, -0.1}, {0, 0, -1}, {-0.4, 0.9, 0.3}};
    for (const Eigen::Vector3d& d : directions) {
        EXPECT_EQ(scene_.count_crossings(inside, d) % 2, 1) << d.transpose();
    }
    // Through the cube (enters and leaves), and away from it.
    EXPECT_EQ(scene_.count_crossings(outside, Eigen::Vector3d(-1.2, 0.8, -0.1)), 2);
    EXPECT_EQ(scene_.count_crossings(outside, Eigen::Vector3d(1, 0, 0)), 0);
    // A ray along a face diagonal hits both triangles of the face at the same t: one crossing.
    EXPECT_EQ(scene_.count_crossings({0.5, 0.5, 0.5}, {1, 0, 0}), 1);
    const std::vector<RayHit> all = scene_.cast_all({0.4, 0.55, 0.45}, {0, 0, -1}, 0.0, 10.0);
    ASSERT_EQ(all.size(), 1u);
    EXPECT_NEAR(all[0].t, 0.45, 1e-6);
}

TEST_F(CubeScene, CastManyMatchesCast) {
    std::vector<Ray> rays;
    for (int i = 0; i < 1000; ++i) {
        const double a = 0.013 * i, b = 0.007 * i;
        rays.push_back({{0.5, 0.5, 0.5},
                        {std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b)},
                        0.0,
                        std::numeric_limits<double>::infinity()});
    }
    rays.push_back({{3, 3, 3}, {1, 1, 1}, 0.0, std::numeric_limits<double>::infinity()});
    const std::vector<RayHit> hits = scene_.cast_many(rays);
    ASSERT_EQ(hits.size(), rays.size());
    for (std::size_t i = 0; i < rays.size(); ++i) {
        const RayHit one = scene_.cast(rays[i].origin, rays[i].direction);
        EXPECT_EQ(hits[i].hit(), one.hit());
        if (one.hit()) {
            EXPECT_DOUBLE_EQ(hits[i].t, one.t);
            EXPECT_EQ(hits[i].primitive_id, one.primitive_id);
        }
    }
    EXPECT_FALSE(hits.back().hit());
}

TEST(RaycastSceneDiscs, RayThroughTheCentreHitsAndOutsideTheRadiusMisses) {
    RaycastScene scene;
    const std::uint32_t id =
        scene.add_discs({{0, 0, 1}, {0, 0, 3}}, {{0, 0, -2}, {1, 0, 1}}, {0.1, 0.5});
    scene.commit();

    const RayHit centre = scene.cast({0, 0, 0}, {0, 0, 1});
    ASSERT_TRUE(centre.hit());
    EXPECT_NEAR(centre.t, 1.0, 1e-6);
    EXPECT_EQ(centre.geometry_id, id);
    EXPECT_EQ(centre.primitive_id, 0u);
    // Disc normals are float32 (the cloud's), so unit to about 1e-7.
    EXPECT_NEAR((centre.normal - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-6);

    // Inside the first disc's radius, then just outside it: the tilted second disc is hit instead.
    EXPECT_EQ(scene.cast({0.09, 0, 0}, {0, 0, 1}).primitive_id, 0u);
    const RayHit past = scene.cast({0.11, 0, 0}, {0, 0, 1});
    ASSERT_TRUE(past.hit());
    EXPECT_EQ(past.primitive_id, 1u);
    EXPECT_NEAR(past.t, 3.0 - 0.11, 1e-6);  // plane x + z = 3
    EXPECT_NEAR((past.normal - Eigen::Vector3d(1, 0, 1).normalized()).norm(), 0.0, 1e-6);

    // Outside both radii (the tilted disc of radius 0.5 reaches |x| < 0.5·cos 45°).
    EXPECT_FALSE(scene.cast({0.2, 0.45, 0}, {0, 0, 1}).hit());
    EXPECT_FALSE(scene.cast({0.0, 0.12, 0}, {0, 0, 1}, 0.0, 2.0).hit());
}

TEST(RaycastSceneErrors, BadGeometryIsRejected) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    RaycastScene scene;
    try {
        scene.add_triangles({{0, 0, 0}, {1, 0, 0}, {0, nan, 0}}, {{0, 1, 2}});
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "raycast_scene");
        EXPECT_EQ(e.message(), "add_triangles: vertex 2 is not finite (or exceeds float range)");
    }
    try {
        scene.add_triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 3}});
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.message(), "add_triangles: face 0 indexes vertex 3 of 3");
    }
    EXPECT_THROW(scene.add_triangles({{0, 0, 0}}, {}), InputError);
    try {
        scene.add_discs({{0, 0, 0}}, {{0, 0, 1}}, {0.0});
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.message(), "add_discs: radius of disc 0 = 0.000000 must be finite and > 0");
    }
    EXPECT_THROW(scene.add_discs({{0, 0, 0}}, {{0, 0, 0}}, {1.0}), InputError);
    EXPECT_THROW(scene.add_discs({{0, 0, 0}}, {{0, 0, 1}}, {1.0, 2.0}), InputError);
}

TEST(RaycastSceneErrors, QueriesNeedACommittedSceneAndAValidRay) {
    RaycastScene scene;
    scene.add_discs({{0, 0, 1}}, {{0, 0, 1}}, {0.1});
    try {
        (void)scene.cast({0, 0, 0}, {0, 0, 1});
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.message(), "cast before commit(): commit the scene first");
    }
    scene.commit();
    EXPECT_THROW((void)scene.cast({0, 0, 0}, {0, 0, 0}), InputError);
    EXPECT_THROW((void)scene.cast({0, 0, 0}, {0, 0, 1}, -1.0), InputError);
    EXPECT_THROW((void)scene.cast({0, 0, 0}, {0, 0, 1}, 2.0, 1.0), InputError);
    // Adding geometry invalidates the commit.
    scene.add_discs({{0, 0, 2}}, {{0, 0, 1}}, {0.1});
    EXPECT_THROW((void)scene.cast({0, 0, 0}, {0, 0, 1}), InputError);
}

TEST(RaycastSceneErrors, EmbreeDeviceErrorsBecomeExceptions) {
    try {
        RaycastScene scene("threads=abc");
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "raycast_scene");
        EXPECT_NE(e.message().find("Embree could not create a device"), std::string::npos)
            << e.message();
    }
}

}  // namespace
}  // namespace fcgrasp
