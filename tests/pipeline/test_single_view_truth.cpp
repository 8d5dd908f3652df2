// Issue 10's ground truth: objects standing on a table, rendered into one depth image, through
// the default depth pipeline (`fcgrasp run DEPTH.png --intrinsics K.json`, completion on), and
// measured against their meshes (pipeline/ground_truth.hpp). The grasp search is made smaller
// and so deterministic (400 points, depth 3, 4 samples per cell: no time budget); `fcgrasp bench
// completion` measures the defaults over 8 azimuths.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "geometry/table_scene.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/ground_truth.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

class SingleViewTruth : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_truth_" +
                std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                std::to_string(::getpid()));
        fs::remove_all(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    SingleViewRun run(const TriangleMesh& object, double azimuth_deg, bool complete = true) {
        SingleViewSetup setup;
        setup.azimuth_rad = azimuth_deg * kPi / 180.0;
        setup.complete = complete;
        setup.overrides = {"grasp.depth=3", "grasp.samples_per_cell=4", "stages.sample.count=400"};
        setup.scratch_dir = (dir_ / std::to_string(std::lround(azimuth_deg))).string();
        const SingleViewRun r = run_single_view(object, setup);
        const CompletionTruth& t = r.truth;
        std::cout << "[ truth ] azimuth " << azimuth_deg << ": "
                  << (r.symmetry.empty() ? "no completion" : r.symmetry) << ", " << t.seen
                  << " seen, " << t.inferred << " inferred, " << 100.0 * t.inferred_on_surface
                  << "% of them within 3 mm; covered " << 100.0 * t.covered_before << "% -> "
                  << 100.0 * t.covered_after << "%; top " << t.top_checked << ": " << t.top_hold
                  << " hold, " << t.top_all_inferred << " all inferred; " << r.grasps_written
                  << " written" << (r.reason.empty() ? "" : " (" + r.reason + ")") << "\n";
        return r;
    }

    /// The aim for an upright symmetric object: completed, the inferred surface on the
    /// object, more of the object covered, >= 8 of the top 10 hold, none all inferred.
    void expect_aim(const SingleViewRun& r) {
        const CompletionTruth& t = r.truth;
        EXPECT_FALSE(r.symmetry.empty());
        EXPECT_GE(t.inferred_on_surface, 0.8);
        EXPECT_GT(t.covered_after, t.covered_before + 0.15);
        ASSERT_EQ(t.top_checked, 10u);
        EXPECT_GE(t.top_hold, 8u);
        EXPECT_EQ(t.top_all_inferred, 0u);
    }
    fs::path dir_;
};

TEST(TableScene, ShapesAreClosedAndWoundOutward) {
    const double kBoxVolume = 0.08 * 0.06 * 0.12;
    EXPECT_NEAR(box_mesh({0.08, 0.06, 0.12}, 0.3).signed_volume(), kBoxVolume, 1e-12);
    // A 48-gon prism: area (n/2) r^2 sin(2 pi / n) times the height.
    EXPECT_NEAR(cylinder_mesh(0.035, 0.12).signed_volume(),
                24.0 * 0.035 * 0.035 * std::sin(2 * kPi / 48) * 0.12, 1e-12);
    // The bowl's walls: positive and far below the solid of revolution it hollows.
    const double bowl = bowl_mesh(0.07, 0.06, 0.004).signed_volume();
    EXPECT_GT(bowl, 0.0);
    EXPECT_LT(bowl, 0.25 * kPi * 0.07 * 0.07 * 0.06);
}

TEST(TableScene, StandsTheObjectOnTheTableAndLooksAtIt) {
    TriangleMesh m = box_mesh({0.1, 0.1, 0.1});
    for (Eigen::Vector3d& p : m.vertices) p += Eigen::Vector3d(1, 2, -0.3);
    const TableScene s = stand_on_table(m);
    EXPECT_TRUE(s.offset.isApprox(Eigen::Vector3d(-1, -2, 0.3)));
    EXPECT_NEAR(s.height, 0.1, 1e-12);
    EXPECT_EQ(s.with_table.faces.size(), s.object.faces.size() + 2);
    const auto cams = table_cameras(4, 0.5, 0.3, 0.05, 0.0);
    ASSERT_EQ(cams.size(), 4u);
    for (const Eigen::Isometry3d& T : cams) {
        EXPECT_NEAR(T.translation().z(), 0.3, 1e-12);
        EXPECT_NEAR(T.translation().head<2>().norm(), 0.5, 1e-12);
        // The optical axis passes through the target.
        const Eigen::Vector3d to = Eigen::Vector3d(0, 0, 0.05) - T.translation();
        EXPECT_NEAR(T.linear().col(2).dot(to.normalized()), 1.0, 1e-12);
        EXPECT_LT(T.linear().col(1).z(), 0.0);  // image down is world down
    }
    EXPECT_NEAR(cams[1].translation().y(), 0.5, 1e-12);  // the second at 90 degrees
}

TEST(TableScene, NearestOnMeshGivesTheFaceAndItsInwardNormal) {
    const TriangleMesh m = box_mesh({0.1, 0.1, 0.1});
    const MeshPoint q = nearest_on_mesh(m, {0.08, 0.01, 0.05});
    EXPECT_TRUE(q.position.isApprox(Eigen::Vector3d(0.05, 0.01, 0.05)));
    EXPECT_TRUE(q.inward_normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
    EXPECT_NEAR(q.distance, 0.03, 1e-12);
    const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    EXPECT_EQ(closest_on_triangle({-1, -1, 0}, a, b, c), a);
    EXPECT_EQ(closest_on_triangle({2, -1, 1}, a, b, c), b);
    EXPECT_TRUE(closest_on_triangle({0.5, -2, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0, 0)));
    EXPECT_TRUE(closest_on_triangle({1, 1, 0}, a, b, c).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}

TEST_F(SingleViewTruth, BoxSeenFromTheSideAndFromACorner) {
    const TriangleMesh box = box_mesh({0.08, 0.06, 0.12}, 0.5);
    for (const double azimuth : {0.0, 135.0}) {
        SCOPED_TRACE(azimuth);
        expect_aim(run(box, azimuth));
    }
}

TEST_F(SingleViewTruth, UprightCylinder) { expect_aim(run(cylinder_mesh(0.035, 0.12), 60.0)); }

TEST_F(SingleViewTruth, Bowl) { expect_aim(run(bowl_mesh(0.07, 0.06, 0.004), 30.0)); }

// The duck seen from its side (its mirror plane, y = 0 of the LineMOD model, faces the camera).
TEST_F(SingleViewTruth, DuckSeenFromItsSide) {
    const TriangleMesh duck = load_mesh(FCGRASP_SOURCE_DIR "/samples/duck.ply", 0.001);
    expect_aim(run(duck, 90.0));
}

// Without completion the same view has no grasp, and says why.
TEST_F(SingleViewTruth, DuckWithoutCompletionHasNoGrasp) {
    const TriangleMesh duck = load_mesh(FCGRASP_SOURCE_DIR "/samples/duck.ply", 0.001);
    const SingleViewRun r = run(duck, 90.0, false);
    EXPECT_EQ(r.grasps_written, 0u);
    EXPECT_NE(r.reason.find("fuse more views"), std::string::npos) << r.reason;
}

// A banana lying on its side has no vertical mirror plane or axis: outside the aim, reported as it
// comes. What must hold anyway: no grasp rests on inferred surface alone.
TEST_F(SingleViewTruth, BananaLyingOnItsSide) {
    const TriangleMesh banana = load_mesh(FCGRASP_SOURCE_DIR "/tests/data/ycb_banana.obj", 1.0);
    const SingleViewRun r = run(banana, 90.0);
    EXPECT_EQ(r.truth.top_all_inferred, 0u);
}

}  // namespace
}  // namespace fcgrasp
