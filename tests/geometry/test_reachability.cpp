// Finger reachability where the answer is known: contacts inside the hole of a torus versus on its
// outside, and contacts of a box standing on a table.
#include <gtest/gtest.h>

#include <random>

#include "geometry/raycast_scene.hpp"
#include "geometry/reachability.hpp"
#include "grasp/error.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

constexpr double kR = 0.10, kr = 0.05;  // the paper's torus, R = 2r

std::vector<Eigen::Vector3f> torus_obstacles() {
    TorusParams t;
    t.major_radius_m = kR;
    t.minor_radius_m = kr;
    t.count = 20000;
    t.seed = 3;
    return to_float(sample_torus(t).positions);
}

// Dense points on the five visible faces of a 10 cm box standing on z = 0 (the bottom face is on
// the table and not seen).
std::vector<Eigen::Vector3f> box_obstacles() {
    std::vector<Eigen::Vector3f> p;
    const int n = 50;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
            const float u = -0.05f + 0.1f * i / n, v = 0.1f * j / n, w = -0.05f + 0.1f * j / n;
            p.emplace_back(u, w, 0.1f);    // top
            p.emplace_back(-0.05f, u, v);  // sides
            p.emplace_back(0.05f, u, v);
            p.emplace_back(u, -0.05f, v);
            p.emplace_back(u, 0.05f, v);
        }
    return p;
}

Plane table() {
    Plane t;
    t.normal = Eigen::Vector3d::UnitZ();
    t.offset = 0.0;
    return t;
}

TEST(Reachability, SpheresAreHit) {
    RaycastScene scene;
    scene.add_spheres({{0, 0, 1}}, 0.1);
    scene.commit();
    const RayHit hit = scene.cast({0, 0, 0}, {0, 0, 1});
    ASSERT_TRUE(hit.hit());
    EXPECT_NEAR(hit.t, 0.9, 1e-5);
    EXPECT_NEAR(hit.normal.z(), -1.0, 1e-4);
}

TEST(Reachability, TorusHoleBlocksAFingerLongerThanTheHole) {
    const auto obstacles = torus_obstacles();
    // Inner equator: the inward normal points away from the axis, the finger comes from the hole
    // and meets the far side of the hole 2 (R - r) = 0.1 m away. Outer equator and top are free.
    const std::vector<Eigen::Vector3d> contacts = {
        {kR - kr, 0, 0}, {0, -(kR - kr), 0}, {kR + kr, 0, 0}, {0, kR, kr}, {-kR, 0, -kr}};
    const std::vector<Eigen::Vector3d> normals = {
        {1, 0, 0}, {0, -1, 0}, {-1, 0, 0}, {0, 0, -1}, {0, 0, 1}};
    ReachabilityParams p;
    p.finger_length = 0.15;
    ReachabilityReport rep;
    auto ok = contact_reachability(contacts, normals, obstacles, std::nullopt, p, &rep);
    EXPECT_EQ(ok, (std::vector<std::uint8_t>{0, 0, 1, 1, 1}));
    EXPECT_EQ(rep.unreachable_by_object, 2u);
    EXPECT_GT(rep.obstacle_radius, 0.0);
    EXPECT_LT(rep.obstacle_radius, 0.01);  // 3 x the ~1.7 mm spacing of 20000 points

    // A finger shorter than the hole reaches the inner equator.
    p.finger_length = 0.05;
    ok = contact_reachability(contacts, normals, obstacles, std::nullopt, p);
    EXPECT_EQ(ok, (std::vector<std::uint8_t>{1, 1, 1, 1, 1}));
}

TEST(Reachability, TableBlocksTheUndersideOfABoxStandingOnIt) {
    const auto obstacles = box_obstacles();
    const std::vector<Eigen::Vector3d> contacts = {
        {0.01, 0.0, 0.0},     // bottom face, on the table
        {0.05, 0.0, 0.05},    // side, middle
        {-0.05, 0.0, 0.004},  // side, just above the table: the finger moves parallel to it
        {0.0, 0.0, 0.1},      // top
        {0.05, 0.02, 0.01}};  // side, normal tilted down: the finger comes up from the table
    const std::vector<Eigen::Vector3d> normals = {
        {0, 0, 1}, {-1, 0, 0}, {1, 0, 0}, {0, 0, -1}, Eigen::Vector3d(-1, 0, -1).normalized()};
    ReachabilityParams p;
    p.finger_length = 0.08;
    ReachabilityReport rep;
    const auto ok = contact_reachability(contacts, normals, obstacles, table(), p, &rep);
    EXPECT_EQ(ok, (std::vector<std::uint8_t>{0, 1, 1, 1, 1}));
    EXPECT_EQ(rep.unreachable_by_plane, 1u);
    // Pointing the last finger's approach downwards (inward normal tilted up) meets the table.
    const std::vector<Eigen::Vector3d> down = {Eigen::Vector3d(-1, 0, 1).normalized()};
    EXPECT_EQ(contact_reachability({{0.05, 0.02, 0.01}}, down, obstacles, table(), p),
              std::vector<std::uint8_t>{0});
    // Without the table, the underside is reachable (nothing below the box).
    EXPECT_EQ(contact_reachability({contacts[0]}, {normals[0]}, obstacles, std::nullopt, p),
              std::vector<std::uint8_t>{1});
}

TEST(Reachability, RejectsBadParameters) {
    ReachabilityParams p;
    p.finger_length = 0.0;
    EXPECT_THROW(contact_reachability({}, {}, {}, std::nullopt, p), InputError);
    p.finger_length = 0.1;
    EXPECT_THROW(contact_reachability({{0, 0, 0}}, {}, {}, std::nullopt, p), InputError);
}

}  // namespace
}  // namespace fcgrasp
