// complete_symmetry against ground truth: objects standing on a table are rendered into one depth
// image (Embree), run through a single-view depth pipeline with the stage, and the completed
// points are compared with the mesh they came from.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "filters/complete_symmetry.hpp"
#include "geometry/knn_tree.hpp"
#include "geometry/render_depth.hpp"
#include "geometry/table_scene.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "io/grasp_json.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/config.hpp"
#include "pipeline/runner.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

struct Measured {
    std::size_t seen = 0, inferred = 0;
    double inferred_near = 0.0;  ///< share of inferred points within 3 mm of the object
    double covered_before = 0.0, covered_after = 0.0;  ///< share of the object's area within 3 mm
    std::string symmetry;
    // With grasp: the top 10 grasps, each contact moved to the nearest point of the object with
    // the object's inward face normal there: how many still pass the exact test.
    std::size_t top = 0, hold = 0, all_inferred = 0;
};

class CompleteSymmetryRender : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_complete_" +
                std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    /// Renders `object` on a table from `eye`, runs the single-view pipeline with the stage and
    /// measures the completion against the object.
    Measured run(const TriangleMesh& object, const Eigen::Vector3d& eye, double noise_m = 0.0,
                 bool grasp = false) {
        CameraIntrinsics k;
        const Eigen::Isometry3d T = look_at(eye, {0, 0, 0.05});
        std::vector<float> z = render_depth(stand_on_table(object).with_table, k, T);
        std::mt19937_64 rng(3);
        std::normal_distribution<float> noise(0.0f, static_cast<float>(noise_m));
        cv::Mat image(static_cast<int>(k.height), static_cast<int>(k.width), CV_16UC1);
        for (std::uint32_t v = 0; v < k.height; ++v)
            for (std::uint32_t u = 0; u < k.width; ++u) {
                float d = z[v * k.width + u];
                if (d > 0 && noise_m > 0) d += noise(rng);
                image.at<std::uint16_t>(static_cast<int>(v), static_cast<int>(u)) =
                    static_cast<std::uint16_t>(std::lround(d * 1000.0f));
            }
        const std::string png = (dir_ / "depth.png").string();
        EXPECT_TRUE(cv::imwrite(png, image));
        const Eigen::Quaterniond q(T.linear());
        std::ostringstream yaml;
        yaml << "source: { type: depth, depth: " << png
             << ", intrinsics: { fx: 525, fy: 525, cx: 319.5, cy: 239.5 }, depth_scale: 0.001,"
             << " pose: [" << eye.x() << ", " << eye.y() << ", " << eye.z() << ", " << q.x() << ", "
             << q.y() << ", " << q.z() << ", " << q.w() << "] }\n"
             << "stages:\n"
             << "  - depth_range: { min: 0.2, max: 3.0 }\n"
             << "  - remove_plane: { distance: 0.005 }\n"
             << "  - voxel_downsample: { leaf_size: 0.003 }\n"
             << "  - select_cluster: { tolerance: 0.02, pick: largest }\n"
             << "  - estimate_normals: { k: 16 }\n"
             << "  - orient_normals: { method: viewpoint }\n"
             << "  - complete_symmetry: {}\n";
        if (grasp)
            yaml << "  - sample: { count: 400, seed: 1 }\n"
                 << "grasp: { depth: 3, samples_per_cell: 4, output_grasps: 10 }\n";
        const PipelineConfig config = parse_pipeline_config(yaml.str(), dir_.string());
        RunOptions options;
        options.grasp = grasp;
        options.output_dir = (dir_ / "out").string();
        const RunResult result = run_pipeline(config, options);
        const Cloud& cloud = result.cloud;

        // The object's surface, densely sampled by area.
        MeshSampleParams sp;
        sp.count = 40000;
        const SurfacePoints surface = sample_mesh_surface(object, sp);
        const KnnTree on_surface(to_float(surface.positions));
        const std::vector<float>* observed = cloud.field("observed");
        Measured m;
        std::vector<Eigen::Vector3f> seen, all;
        std::size_t near = 0;
        std::vector<KnnTree::Neighbour> found;
        for (std::size_t i = 0; i < cloud.size(); ++i) {
            const bool is_seen = observed == nullptr || (*observed)[i] > 0.5f;
            all.push_back(cloud.positions[i]);
            if (is_seen) {
                seen.push_back(cloud.positions[i]);
                ++m.seen;
                continue;
            }
            ++m.inferred;
            on_surface.nearest_sorted(cloud.positions[i], 1, found);
            near += std::sqrt(found[0].first) <= 0.003f;
        }
        m.inferred_near = m.inferred ? static_cast<double>(near) / m.inferred : 0.0;
        const auto covered = [&](const std::vector<Eigen::Vector3f>& points) {
            const KnnTree tree(points);
            std::size_t hit = 0;
            for (const Eigen::Vector3d& p : surface.positions) {
                tree.nearest_sorted(p.cast<float>(), 1, found);
                hit += std::sqrt(found[0].first) <= 0.003f;
            }
            return static_cast<double>(hit) / surface.size();
        };
        m.covered_before = covered(seen);
        m.covered_after = covered(all);
        for (const StageRecord& rec : result.stages) {
            if (rec.name != "complete_symmetry") continue;
            for (const auto& [key, text] : rec.report.notes) {
                if (key == "symmetry") m.symmetry = text;
                std::cout << "[ complete ] " << key << ": " << text << "\n";
            }
            for (const auto& [key, value] : rec.report.counters)
                std::cout << "[ complete ] " << key << " = " << value << "\n";
        }
        if (grasp && result.grasps) {
            const std::vector<float>* obs = cloud.field("observed");
            for (const PlannedGrasp& g : result.grasps->grasps) {
                std::array<Eigen::Vector3d, 4> x, n;
                int inferred = 0;
                for (int c = 0; c < 4; ++c) {
                    const MeshPoint on_mesh =
                        nearest_on_mesh(object, cloud.positions[g.indices[c]].cast<double>());
                    x[c] = on_mesh.position;
                    n[c] = on_mesh.inward_normal;
                    inferred += obs && (*obs)[g.indices[c]] < 0.5f;
                }
                ++m.top;
                m.hold +=
                    test_force_closure(x, n, WrenchFrame{}, ForceClosureParams{}).force_closure;
                m.all_inferred += inferred == 4;
            }
            // grasps.json says which contacts each grasp rests on.
            const nlohmann::json doc = read_json((dir_ / "out" / "grasps.json").string());
            EXPECT_EQ(doc["grasps"].size(), result.grasps->grasps.size());
            for (const auto& g : doc["grasps"]) {
                int inferred = 0;
                for (int c = 0; c < 4; ++c) {
                    const bool contact_seen = (*obs)[g["indices"][c].get<std::size_t>()] > 0.5f;
                    EXPECT_EQ(g["observed"][c].get<bool>(), contact_seen);
                    inferred += contact_seen ? 0 : 1;
                }
                EXPECT_EQ(g["num_inferred"].get<int>(), inferred);
            }
            EXPECT_EQ(doc["stats"]["filters"]["min_observed_contacts"]["value"], 1);
            std::cout << "[ complete ] top " << m.top << " grasps: " << m.hold
                      << " hold on the object's mesh, " << m.all_inferred << " all inferred\n";
        }
        std::cout << "[ complete ] " << m.seen << " seen, " << m.inferred << " inferred ("
                  << m.symmetry << "), " << 100.0 * m.inferred_near
                  << "% of them within 3 mm of the object; object covered "
                  << 100.0 * m.covered_before << "% -> " << 100.0 * m.covered_after << "%\n";
        return m;
    }
    fs::path dir_;
};

// Measured: two perpendicular mirror planes, 100% of the inferred points within 3 mm, coverage
// 51% -> 87%.
TEST_F(CompleteSymmetryRender, BoxSeenFromACorner) {
    const Measured m = run(box_mesh({0.08, 0.06, 0.12}, 0.5), {0.0, -0.45, 0.40});
    EXPECT_GT(m.inferred, m.seen / 2);
    EXPECT_GE(m.inferred_near, 0.8);
    EXPECT_GT(m.covered_after, m.covered_before + 0.25);
}

// With 0.5 mm of depth noise. Measured: a full rotation about an axis 0.9 mm from the true one,
// 99.97% of the inferred points within 3 mm, coverage 47% -> 86%. (With 1 mm of noise the axis
// lands 2.3 mm nearer the camera and 41% are within 3 mm: not reached yet.)
TEST_F(CompleteSymmetryRender, UprightCylinderWithNoise) {
    const Measured m = run(cylinder_mesh(0.035, 0.12), {0.1, -0.45, 0.35}, 0.0005);
    EXPECT_GT(m.inferred, m.seen / 2);
    EXPECT_GE(m.inferred_near, 0.8);
    EXPECT_GT(m.covered_after, m.covered_before + 0.25);
}

// The aim: at least 80% of the top-10 grasps hold on the real mesh, and never a grasp
// whose contacts are all inferred.
TEST_F(CompleteSymmetryRender, TopGraspsOfACompletedBoxHoldOnTheBox) {
    const Measured m = run(box_mesh({0.08, 0.06, 0.12}, 0.5), {0.0, -0.45, 0.40}, 0.0, true);
    ASSERT_EQ(m.top, 10u);
    EXPECT_GE(m.hold, 8u);
    EXPECT_EQ(m.all_inferred, 0u);
}

TEST_F(CompleteSymmetryRender, TopGraspsOfACompletedCylinderHoldOnTheCylinder) {
    const Measured m = run(cylinder_mesh(0.035, 0.12), {0.1, -0.45, 0.35}, 0.0005, true);
    ASSERT_EQ(m.top, 10u);
    EXPECT_GE(m.hold, 8u);
    EXPECT_EQ(m.all_inferred, 0u);
}

TEST(CompleteSymmetry, SeveralSensorsAreLeftAsTheyWere) {
    Cloud in;
    for (int i = 0; i < 40; ++i) {
        in.positions.emplace_back(0.01f * i, 0.0f, 0.0f);
        in.normals.emplace_back(0.0f, 0.0f, 1.0f);
    }
    in.normals_inward = true;
    in.sensors.resize(2);
    in.sensor_ids.assign(40, 0);
    StageReport report;
    const Cloud out = CompleteSymmetry(CompleteSymmetryParams{}).run(in, report);
    EXPECT_EQ(out.positions, in.positions);
    bool said = false;
    for (const auto& [key, text] : report.notes)
        said |= key == "reason" && text.find("not a single view") != std::string::npos;
    EXPECT_TRUE(said);
}

TEST(CompleteSymmetry, NeedsInwardNormals) {
    Cloud in;
    in.positions = {{0, 0, 0}, {1, 0, 0}};
    in.normals = {{0, 0, 1}, {0, 0, 1}};
    in.sensors.resize(1);
    StageReport report;
    EXPECT_THROW((void)CompleteSymmetry(CompleteSymmetryParams{}).run(in, report), InputError);
}

TEST(CompleteSymmetryParams, ValidateRejectsBadValues) {
    const auto rejected = [](CompleteSymmetryParams p, const std::string& message) {
        try {
            p.validate();
            ADD_FAILURE() << "expected InputError: " << message;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), "complete_symmetry");
            EXPECT_EQ(e.message(), message);
        }
    };
    EXPECT_NO_THROW(CompleteSymmetryParams{}.validate());
    CompleteSymmetryParams p;
    p.kind = "spiral";
    rejected(p, "kind = \"spiral\" must be auto, mirror or rotational");
    p = {};
    p.angle_step_deg = 0;
    rejected(p, "angle_step_deg = 0 must be in (0, 45]");
    p = {};
    p.resolution = -1;
    rejected(p, "resolution = -1 must be > 0 (metres)");
    p = {};
    p.max_violations = 1;
    rejected(p, "max_violations = 1 must be in [0, 1)");
    p = {};
    p.min_inferred = 0;
    rejected(p, "min_inferred = 0 must be in (0, 1]");
    p = {};
    p.evaluation_points = 3;
    rejected(p, "evaluation_points = 3 must be >= 16");
}

}  // namespace
}  // namespace fcgrasp
