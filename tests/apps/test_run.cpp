// End-to-end tests of `fcgrasp run` on the sample configs, and of its bad-input paths.
#include <gtest/gtest.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "grasp/force_closure.hpp"
#include "grasp/planner.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "pipeline/provenance.hpp"
#include "report/report.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class RunTest : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_run_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        // The outputs get a folder of their own: dir_ holds the test's files (config, stderr),
        // which fcgrasp refuses to replace.
        out_ = dir_ / "out";
    }
    void TearDown() override { fs::remove_all(dir_); }

    /// Runs the binary; returns the exit code and keeps stderr's last line.
    int run(const std::string& args) {
        const std::string err = (dir_ / "stderr.txt").string();
        const int status = std::system(
            (std::string(FCGRASP_BINARY) + " " + args + " 2>" + err + " >/dev/null").c_str());
        std::ifstream in(err);
        last_line_.clear();
        for (std::string line; std::getline(in, line);)
            if (!line.empty()) last_line_ = line;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    std::string sample(const std::string& name) const {
        return std::string(FCGRASP_SOURCE_DIR) + "/samples/" + name;
    }
    std::string write_config(const std::string& text) const {
        const std::string path = (dir_ / "config.yaml").string();
        std::ofstream(path) << text;
        return path;
    }
    /// Checks the output set and returns grasps.json.
    nlohmann::json check_outputs(const fs::path& out) const {
        for (const char* f : {"points.pcd", "config.resolved.yaml", "stages.json", "grasps.json",
                              "grasps.ply", "report.png"})
            EXPECT_TRUE(fs::exists(out / f)) << f;
        for (const auto& e : fs::directory_iterator(out))
            EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << e.path();
        const auto stages = read_json((out / "stages.json").string());
        EXPECT_TRUE(stages["source"]["points"].get<int>() > 0);
        const auto grasps = read_json((out / "grasps.json").string());
        // Version 2 when segment_objects found objects: each grasp names one of them.
        EXPECT_TRUE(grasps["format"] == "fcgrasp.grasps/1" ||
                    grasps["format"] == "fcgrasp.grasps/2")
            << grasps["format"];
        if (grasps["format"] == "fcgrasp.grasps/2") {
            std::set<int> ids;
            for (const auto& o : grasps["objects"]) ids.insert(o["id"].get<int>());
            for (const auto& g : grasps["grasps"]) EXPECT_EQ(ids.count(g["object"].get<int>()), 1u);
        }
        // The picture and the PLY were written, so nothing to warn about (always an array).
        EXPECT_EQ(grasps["warnings"], nlohmann::json::array());
        EXPECT_EQ(grasps["run_id"], stages["run_id"]);
        const std::string run_id = grasps["run_id"].get<std::string>();
        EXPECT_FALSE(run_id.empty());
        // Every file of the set carries the run id.
        for (const char* f : {"points.pcd", "config.resolved.yaml", "grasps.ply"})
            EXPECT_NE(read_text(out / f, 4096).find(run_id), std::string::npos) << f;
        // The points the indices refer to: points.pcd holds them in order.
        const SurfacePoints points = read_surface_points_pcd((out / "points.pcd").string());
        EXPECT_EQ(points.size(), grasps["stats"]["num_points"].get<std::size_t>());
        const YAML::Node resolved = YAML::LoadFile((out / "config.resolved.yaml").string());
        EXPECT_TRUE(resolved["grasp"]["diversity"]);
        // Provenance: the version, and a SHA-256 per input file that matches the file.
        const auto& prov = grasps["provenance"];
        EXPECT_EQ(prov["program"], "fcgrasp");
        EXPECT_FALSE(prov["version"].get<std::string>().empty());
        EXPECT_TRUE(prov["resolved_config"].is_object());
        for (const auto& input : prov["inputs"]) {
            EXPECT_EQ(input["sha256"].get<std::string>().size(), 64u);
            EXPECT_EQ(input["sha256"], sha256_file(input["path"].get<std::string>()));
        }
        // The picture: the documented size, not blank.
        const cv::Mat report = cv::imread((out / "report.png").string());
        EXPECT_EQ(report.cols, kReportWidth);
        EXPECT_EQ(report.rows, kReportHeight);
        if (!report.empty()) {
            cv::Scalar mean, stddev;
            cv::meanStdDev(report, mean, stddev);
            EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 10.0);
        }
        ForceClosureParams fc;
        fc.half_angle_deg = grasps["parameters"]["half_angle_deg"].get<double>();
        double previous = 1e9;
        for (const auto& g : grasps["grasps"]) {
            std::array<Eigen::Vector3d, 4> x, n;
            for (int k = 0; k < 4; ++k)
                for (int a = 0; a < 3; ++a) {
                    x[k][a] = g["positions"][k][a].get<double>();
                    n[k][a] = g["normals"][k][a].get<double>();
                }
            EXPECT_TRUE(test_force_closure(x, n, WrenchFrame{}, fc).force_closure);
            for (int k = 0; k < 4; ++k) {  // indices refer to points.pcd
                const auto i = g["indices"][k].get<std::size_t>();
                if (i >= points.size()) {
                    ADD_FAILURE() << "index " << i << " past points.pcd";
                    continue;
                }
                EXPECT_LT((points.positions[i] - x[k]).norm(), 1e-6);
            }
            // One total order: by score = ε × inferred_weight^num_inferred where contacts are
            // inferred (a completed view), else by ε.
            double key = g["epsilon"].get<double>();
            if (g.contains("num_inferred")) {
                key = g["score"].get<double>();
                EXPECT_NEAR(key,
                            g["epsilon"].get<double>() *
                                std::pow(grasps["parameters"]["inferred_weight"].get<double>(),
                                         g["num_inferred"].get<int>()),
                            1e-12);
            }
            EXPECT_LE(key, previous);
            previous = key;
        }
        return grasps;
    }
    static std::string read_text(const fs::path& path, std::size_t max_bytes) {
        std::ifstream in(path, std::ios::binary);
        std::string text(max_bytes, '\0');
        in.read(&text[0], static_cast<std::streamsize>(max_bytes));
        text.resize(static_cast<std::size_t>(in.gcount()));
        return text;
    }
    static std::array<Eigen::Vector3d, 4> contacts(const nlohmann::json& g) {
        std::array<Eigen::Vector3d, 4> x;
        for (int k = 0; k < 4; ++k)
            for (int a = 0; a < 3; ++a) x[k][a] = g["positions"][k][a].get<double>();
        return x;
    }
    fs::path dir_, out_;
    std::string last_line_;
};

/// The written grasps of a single-view run with the camera at the origin that rest an observed
/// contact on an inward normal facing the camera (impossible for a surface the camera saw;
/// inferred contacts, `observed: false`, lie on the unseen side, whose normals face it).
int grasps_facing_the_camera(const nlohmann::json& doc) {
    int facing = 0;
    for (const auto& g : doc["grasps"]) {
        bool any = false;
        for (int f = 0; f < 4; ++f) {
            if (g.contains("observed") && !g["observed"][f].get<bool>()) continue;
            double dot = 0.0;
            for (int a = 0; a < 3; ++a)
                dot += g["positions"][f][a].get<double>() * g["normals"][f][a].get<double>();
            any = any || dot < 0.0;
        }
        facing += any;
    }
    return facing;
}

constexpr const char* kSmall =
    " --set grasp.depth=2 --set grasp.output_grasps=20 --set grasp.samples_per_cell=4 -q";

TEST_F(RunTest, TorusSample) {
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() +
                  " --set source.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    EXPECT_GT(grasps["grasps"].size(), 10u);
    EXPECT_LE(grasps["grasps"].size(), 20u);
}

TEST_F(RunTest, DuckSample) {
    ASSERT_EQ(run("run " + sample("duck.yaml") + " -o " + out_.string() +
                  " --set source.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    EXPECT_GT(grasps["grasps"].size(), 10u);
    EXPECT_LE(grasps["grasps"].size(), 20u);
}

/// The named float field `name` of a PCD file, or empty when it has none.
std::vector<float> pcd_field(const fs::path& path, const std::string& name) {
    pcl::PCLPointCloud2 cloud;
    if (pcl::io::loadPCDFile(path.string(), cloud) != 0) return {};
    for (const pcl::PCLPointField& f : cloud.fields) {
        if (f.name != name || f.datatype != pcl::PCLPointField::FLOAT32) continue;
        std::vector<float> values(cloud.width * cloud.height);
        for (std::size_t i = 0; i < values.size(); ++i)
            std::memcpy(&values[i], &cloud.data[i * cloud.point_step + f.offset], sizeof(float));
        return values;
    }
    return {};
}

// Issue 14: orient_normals' confidence reaches points.pcd, grasps.json counts the grasps its
// filter removed, and no written contact is below grasp.min_orientation_confidence.
TEST_F(RunTest, BunnyScansFusedAndOrientedByRayCasting) {
    for (const std::string threshold : {"0.5", "0.999"}) {
        SCOPED_TRACE(threshold);
        ASSERT_EQ(run("run " + sample("bunny_scans.yaml") + " -o " + out_.string() +
                      " --set stages.sample.count=300 --set grasp.min_orientation_confidence=" +
                      threshold + kSmall),
                  0)
            << last_line_;
        const auto doc = check_outputs(out_);
        EXPECT_GT(doc["grasps"].size(), 0u);
        const auto& filter = doc["stats"]["filters"]["min_orientation_confidence"];
        EXPECT_EQ(filter["value"].get<double>(), std::stod(threshold));
        const std::vector<float> confidence =
            pcd_field(out_ / "points.pcd", "orientation_confidence");
        ASSERT_EQ(confidence.size(), 300u);
        std::size_t below = 0;
        for (const float c : confidence) {
            EXPECT_GE(c, 0.0f);
            EXPECT_LE(c, 1.0f);
            below += c < std::stof(threshold);
        }
        for (const auto& g : doc["grasps"])
            for (int k = 0; k < 4; ++k)
                EXPECT_GE(confidence[g["indices"][k].get<std::size_t>()], std::stof(threshold));
        // A threshold above some points' confidence removes the grasps resting on them.
        if (below > 0) {
            EXPECT_GT(filter["removed"].get<std::uint64_t>(), 0u);
        }
        if (threshold == "0.999") {
            EXPECT_GT(below, 0u);
        }
    }
}

// Issue 10: one real depth frame gives grasps once its unseen side is completed by symmetry;
// with --no-complete it gives none and says why.
TEST_F(RunTest, SingleKinectViewIsCompletedAndGivesGrasps) {
    ASSERT_EQ(run("run " + sample("kinect_depth.yaml") + " -o " + out_.string() +
                  " --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    EXPECT_GT(grasps["grasps"].size(), 0u);
    for (const auto& g : grasps["grasps"]) EXPECT_LT(g["num_inferred"].get<int>(), 4);
    const auto stages = read_json((out_ / "stages.json").string());
    bool completed = false;
    for (const auto& st : stages["stages"])
        completed |= st["name"] == "complete_symmetry" && st["completed"].get<double>() == 1.0;
    EXPECT_TRUE(completed);
    EXPECT_EQ(grasps_facing_the_camera(grasps), 0);
}

TEST_F(RunTest, SingleKinectViewWithoutCompletionGivesNoGraspAndSaysWhy) {
    ASSERT_EQ(run("run " + sample("kinect_depth.yaml") + " -o " + out_.string() +
                  " --no-complete --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    EXPECT_TRUE(grasps["grasps"].empty());
    EXPECT_NE(grasps["reason"].get<std::string>().find("fuse more views"), std::string::npos);
    const std::string resolved = read_text(out_ / "config.resolved.yaml", 1 << 20);
    EXPECT_EQ(resolved.find("complete_symmetry"), std::string::npos) << resolved;
}

TEST_F(RunTest, DuckDepthViewsFused) {
    ASSERT_EQ(run("run " + sample("duck_depth_views.yaml") + " -o " + out_.string() +
                  " --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    EXPECT_GT(check_outputs(out_)["grasps"].size(), 0u);
}

// The real single views: a completion infers no more than one view supports (issue 25: at most
// 60% of the object after thinning); the milk carton then gives grasps, none resting only on
// inferred points. The mug's stereo view supports only a mirror that gives no concurrent grasp at
// 300 points (its 2-fold rotation puts the handle outside the mug's silhouette, and the mirror
// the earlier code chose copied the mug beside itself), so it says why instead.
// With --no-complete no concurrent grasp, and the reason says to fuse more views.
class SingleView : public RunTest, public ::testing::WithParamInterface<const char*> {};
TEST_P(SingleView, IsCompletedAndGivesGrasps) {
    ASSERT_EQ(run("run " + sample(GetParam()) + " -o " + out_.string() +
                  " --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    const auto stages = read_json((out_ / "stages.json").string());
    bool completed = false;
    for (const auto& st : stages["stages"]) {
        if (st["name"] != "complete_symmetry" || st["completed"].get<double>() != 1.0) continue;
        completed = true;
        EXPECT_LE(st["inferred_point_share"].get<double>(), 0.6);
        EXPECT_LE(st["outside_silhouette_share"].get<double>(), 0.1);
    }
    EXPECT_TRUE(completed);
    if (std::string(GetParam()) == "milk_carton.yaml") {
        EXPECT_GT(grasps["grasps"].size(), 0u) << grasps["reason"];
    } else if (grasps["grasps"].empty()) {
        EXPECT_NE(grasps["reason"].get<std::string>().find("half-space"), std::string::npos)
            << grasps["reason"];
    }
    for (const auto& g : grasps["grasps"]) EXPECT_LT(g["num_inferred"].get<int>(), 4);
}
TEST_P(SingleView, WithoutCompletionGivesNoGraspAndSaysWhy) {
    ASSERT_EQ(run("run " + sample(GetParam()) + " -o " + out_.string() +
                  " --no-complete --set stages.sample.count=300" + kSmall),
              0)
        << last_line_;
    const auto grasps = check_outputs(out_);
    EXPECT_TRUE(grasps["grasps"].empty());
    EXPECT_NE(grasps["reason"].get<std::string>().find("fuse more views"), std::string::npos)
        << grasps["reason"];
}
INSTANTIATE_TEST_SUITE_P(Samples, SingleView,
                         ::testing::Values("milk_carton.yaml", "mug_on_table.yaml"));

TEST_F(RunTest, MugOnTableKeepsTheTableForReachability) {
    ASSERT_EQ(run("run " + sample("mug_on_table.yaml") + " -o " + out_.string() +
                  " --set stages.sample.count=300 --no-grasp -q"),
              0)
        << last_line_;
    const auto stages = read_json((out_ / "stages.json").string());
    bool removed = false;
    for (const auto& s : stages["stages"])
        if (s["name"] == "remove_plane") removed = s["points_out"] < s["points_in"];
    EXPECT_TRUE(removed);
}

TEST_F(RunTest, HandFiltersHold) {
    // Torus R = 0.1, r = 0.05: separation 4 cm, span 25 cm, fingers of 15 cm that cannot reach
    // into the 10 cm hole, and diversity at 2 cm.
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() +
                  " --set source.count=300 --set grasp.min_contact_separation=0.04"
                  " --set grasp.max_span=0.25 --set grasp.require_reachable=true"
                  " --set grasp.finger_length=0.15 --set grasp.diversity_distance=0.02" +
                  kSmall),
              0)
        << last_line_;
    const auto doc = check_outputs(out_);
    const auto& f = doc["stats"]["filters"];
    EXPECT_GT(f["min_contact_separation"]["removed"].get<int>(), 0);
    EXPECT_GT(f["require_reachable"]["removed"].get<int>(), 0);
    EXPECT_EQ(doc["stats"]["num_output_candidates"].get<int>() +
                  f["min_contact_separation"]["removed"].get<int>() +
                  f["max_span"]["removed"].get<int>() +
                  f["require_reachable"]["removed"].get<int>(),
              doc["stats"]["num_grasps"].get<int>());
    ASSERT_GT(doc["grasps"].size(), 0u);
    std::vector<std::array<Eigen::Vector3d, 4>> seen;
    for (const auto& g : doc["grasps"]) {
        const auto x = contacts(g);
        for (int a = 0; a < 4; ++a) {
            EXPECT_TRUE(g["reachable"][a].get<bool>());
            // Nothing on the inner half of the tube facing the hole (distance to the axis < R).
            const double radial = std::hypot(x[a].x(), x[a].y());
            const Eigen::Vector3d n(g["normals"][a][0], g["normals"][a][1], g["normals"][a][2]);
            const Eigen::Vector3d away(x[a].x() / radial, x[a].y() / radial, 0.0);
            EXPECT_FALSE(radial < 0.1 - 0.03 && n.dot(away) > 0.9) << x[a].transpose();
            for (int b = a + 1; b < 4; ++b) {
                EXPECT_GE((x[a] - x[b]).norm(), 0.04 - 1e-9);
                EXPECT_LE((x[a] - x[b]).norm(), 0.25 + 1e-9);
            }
        }
        for (const auto& t : seen) EXPECT_FALSE(similar_grasps(x, t, 0.02));
        seen.push_back(x);
    }
}

TEST_F(RunTest, FiltersThatRemoveEverythingAreNamed) {
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() +
                  " --set source.count=300 --set grasp.max_span=0.01" + kSmall),
              0)
        << last_line_;
    const auto doc = check_outputs(out_);
    EXPECT_TRUE(doc["grasps"].empty());
    EXPECT_NE(doc["reason"].get<std::string>().find("grasp.max_span"), std::string::npos)
        << doc["reason"];
}

TEST_F(RunTest, DefaultPipelineForAMeshInMillimetres) {
    // The duck is in millimetres; the default pipeline must notice and work in metres.
    ASSERT_EQ(run("run " + sample("duck.ply") + " -o " + out_.string() + " --count 300" + kSmall),
              0)
        << last_line_;
    const auto doc = check_outputs(out_);
    EXPECT_GT(doc["grasps"].size(), 0u);
    const YAML::Node resolved = YAML::LoadFile((out_ / "config.resolved.yaml").string());
    EXPECT_EQ(resolved["source"]["type"].as<std::string>(), "mesh");
    EXPECT_EQ(resolved["source"]["units"].as<std::string>(), "mm");
    EXPECT_LT(doc["torque_reference"]["length"].get<double>(), 1.0);  // metres, not millimetres
}

TEST_F(RunTest, DefaultPipelineForAScan) {
    // A scan of several views (points hidden behind others seen from the origin): sizes from its
    // bounding box and ray-cast orientation.
    ASSERT_EQ(
        run("run " + std::string(FCGRASP_SOURCE_DIR) + "/tests/data/bunny_scans/bun045.pcd -o " +
            out_.string() + " --count 300" + kSmall),
        0)
        << last_line_;
    const auto doc = check_outputs(out_);
    EXPECT_FALSE(doc.contains("reason") && doc["grasps"].size() > 0);
    const std::string text = read_text(out_ / "config.resolved.yaml", 1 << 20);
    EXPECT_NE(text.find("a scan from several views"), std::string::npos) << text;
    const YAML::Node resolved = YAML::LoadFile((out_ / "config.resolved.yaml").string());
    EXPECT_EQ(resolved["stages"][0]["voxel_downsample"]["leaf_size"].as<double>() > 0.0, true);
}

TEST_F(RunTest, DefaultPipelineErrors) {
    EXPECT_EQ(run("run " + std::string(FCGRASP_SOURCE_DIR) +
                  "/tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff -o " +
                  (dir_ / "o").string() + " -q"),
              2);
    EXPECT_NE(last_line_.find("--intrinsics"), std::string::npos) << last_line_;
    EXPECT_FALSE(fs::exists(dir_ / "o"));
    EXPECT_EQ(run("run " + (dir_ / "missing.pcd").string() + " -q"), 2);
    EXPECT_NE(last_line_.find("missing.pcd: no such file"), std::string::npos) << last_line_;
    std::ofstream(dir_ / "notes.txt") << "hello";
    EXPECT_EQ(run("run " + (dir_ / "notes.txt").string() + " -q"), 2);
    EXPECT_NE(last_line_.find("notes.txt: '.txt' is not a known input"), std::string::npos)
        << last_line_;
}

TEST_F(RunTest, JsonProgressIsOneObjectPerLine) {
    const std::string err = (dir_ / "progress.txt").string();
    const int status = std::system(
        (std::string(FCGRASP_BINARY) + " run " + sample("torus.yaml") + " -o " +
         (dir_ / "o").string() + " --set source.count=300 --set grasp.depth=2 --json-progress 2>" +
         err + " >/dev/null")
            .c_str());
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    std::ifstream in(err);
    int lines = 0;
    nlohmann::json last;
    for (std::string line; std::getline(in, line); ++lines) {
        ASSERT_NO_THROW(last = nlohmann::json::parse(line)) << line;
        EXPECT_TRUE(last.contains("event"));
    }
    EXPECT_GE(lines, 3);
    EXPECT_EQ(last["event"], "done");
    EXPECT_TRUE(fs::exists(last["report_png"].get<std::string>()));
}

TEST_F(RunTest, QuietPrintsNothing) {
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() +
                  " --set source.count=200 --set grasp.depth=1 -q"),
              0);
    EXPECT_TRUE(last_line_.empty()) << last_line_;
}

TEST_F(RunTest, UntilStopsAfterTheStageAndDumpsStages) {
    ASSERT_EQ(run("run " + sample("kinect_depth.yaml") + " -o " + out_.string() +
                  " --until voxel_downsample --dump-stages -q"),
              0)
        << last_line_;
    EXPECT_FALSE(fs::exists(out_ / "grasps.json"));
    EXPECT_TRUE(fs::exists(out_ / "stages" / "02_voxel_downsample.pcd"));
    EXPECT_EQ(read_json((out_ / "stages.json").string())["stages"].size(), 3u);
}

TEST_F(RunTest, OutputsReplaceOnlyAFolderFcgraspWrote) {
    const std::string args = " --set source.count=200 --set grasp.depth=1 -q";
    // A user's folder (here the test's own, holding config.yaml and stderr.txt) is refused before
    // anything runs, and left as it was.
    write_config("source: {type: torus}\n");
    EXPECT_EQ(run("run " + sample("torus.yaml") + " -o " + dir_.string() + args), 2);
    EXPECT_NE(last_line_.find("did not write"), std::string::npos) << last_line_;
    EXPECT_FALSE(fs::exists(dir_ / "grasps.json"));
    EXPECT_TRUE(fs::exists(dir_ / "config.yaml"));

    // A run's folder carries the marker and is replaced as a whole by the next run: a file that
    // only the old set had is gone, and no temporary folder is left beside it.
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() + args), 0) << last_line_;
    EXPECT_TRUE(fs::exists(out_ / ".fcgrasp-output"));
    const std::string first = read_json((out_ / "grasps.json").string())["run_id"];
    fs::create_directories(out_ / "stages");  // as a --dump-stages run would leave
    // A stale temporary folder of a killed run (its process is gone) is cleaned up.
    const fs::path stale = dir_ / ".fcgrasp-tmp-out-1234abcd-999999999";
    fs::create_directories(stale);
    ASSERT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() + args), 0) << last_line_;
    EXPECT_NE(read_json((out_ / "grasps.json").string())["run_id"], first);
    EXPECT_FALSE(fs::exists(out_ / "stages"));
    EXPECT_FALSE(fs::exists(stale));
    for (const auto& e : fs::directory_iterator(dir_))
        EXPECT_EQ(e.path().filename().string().rfind(".fcgrasp-tmp-", 0), std::string::npos)
            << e.path();

    // An older fcgrasp's folder (only files a run writes, no marker) may be replaced too.
    fs::remove(out_ / ".fcgrasp-output");
    EXPECT_EQ(run("run " + sample("torus.yaml") + " -o " + out_.string() + args), 0) << last_line_;
}

TEST_F(RunTest, UntilTheLastStageStillSkipsTheSearch) {
    // --until means "stop after this stage", also when it is the last one (--no-grasp is "all
    // stages, no search").
    ASSERT_EQ(
        run("run " + sample("kinect_depth.yaml") + " -o " + out_.string() + " --until sample -q"),
        0)
        << last_line_;
    EXPECT_FALSE(fs::exists(out_ / "grasps.json"));
    EXPECT_TRUE(fs::exists(out_ / "points.pcd"));
}

/// `fcgrasp run FILE` with no config (intrinsics for depth images, nothing else) on every sample
/// and test-data file: exit 0 with grasps or a reason, and no single view's grasp on a normal
/// facing the camera. The search is kept small (D = 2, 200 points) for the test's time.
struct DefaultRun {
    std::string file, intrinsics;
};
class DefaultPipelineOnRealFiles : public RunTest,
                                   public ::testing::WithParamInterface<DefaultRun> {};

TEST_P(DefaultPipelineOnRealFiles, ExitsZeroWithGraspsOrAReason) {
    const std::string root = std::string(FCGRASP_SOURCE_DIR) + "/";
    std::string args = "run " + root + GetParam().file + " -o " + out_.string() +
                       " --count 200 --set grasp.depth=2 -q";
    if (!GetParam().intrinsics.empty()) args += " --intrinsics " + root + GetParam().intrinsics;
    ASSERT_EQ(run(args), 0) << last_line_;
    const auto doc = read_json((out_ / "grasps.json").string());
    EXPECT_TRUE(!doc["grasps"].empty() || doc.contains("reason")) << doc["stats"];
    const std::string resolved = read_text(out_ / "config.resolved.yaml", 1 << 20);
    if (resolved.find("single view") != std::string::npos) {
        EXPECT_EQ(grasps_facing_the_camera(doc), 0);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Files, DefaultPipelineOnRealFiles,
    ::testing::Values(DefaultRun{"samples/duck.ply", ""},
                      DefaultRun{"samples/pcl_scans/milk.pcd", ""},
                      DefaultRun{"samples/pcl_scans/table_scene_mug_stereo_textured.pcd", ""},
                      DefaultRun{"samples/duck_depth_views/depth_00.png",
                                 "samples/duck_depth_views/intrinsics.json"},
                      DefaultRun{"tests/data/ycb_banana.obj", ""},
                      DefaultRun{"tests/data/bunny_scans/bun000.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun045.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun090.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun180.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun270.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun315.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/chin.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/ear_back.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/top2.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/top3.pcd", ""},
                      DefaultRun{"tests/data/bunny_scans/bun_zipper_res2.ply", ""},
                      DefaultRun{"tests/data/kinect_depth/frame_20121214T142255.814212_xyz.pcd",
                                 ""},
                      DefaultRun{"tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff",
                                 "tests/data/kinect_depth/frame_20121214T142255.814212.xml"},
                      DefaultRun{"tests/data/pcl_scans/bun01.pcd", ""},
                      DefaultRun{"tests/data/open3d_rgbd/TUM_depth.png",
                                 "tests/data/open3d_rgbd/camera_primesense.json"}));

TEST_F(RunTest, OrganisedPcdIsASingleViewOrientedFromItsSensor) {
    // A real organised Kinect cloud with NaN holes: no false error, recognised as one camera
    // frame and oriented away from the camera, so no grasp rests on a normal facing it.
    ASSERT_EQ(run("run " + std::string(FCGRASP_SOURCE_DIR) +
                  "/tests/data/kinect_depth/frame_20121214T142255.814212_xyz.pcd -o " +
                  out_.string() + " --count 300 --set grasp.depth=2 -q"),
              0)
        << last_line_;
    const std::string resolved = read_text(out_ / "config.resolved.yaml", 1 << 20);
    EXPECT_NE(resolved.find("single view (organised 640 x 480"), std::string::npos) << resolved;
    EXPECT_NE(resolved.find("method: viewpoint"), std::string::npos);
    const auto stages = read_json((out_ / "stages.json").string());
    EXPECT_GT(stages["source"]["holes"].get<int>(), 0);
    EXPECT_EQ(grasps_facing_the_camera(read_json((out_ / "grasps.json").string())), 0);
}

TEST_F(RunTest, UnorganisedSingleViewIsRecognisedByVisibility) {
    ASSERT_EQ(run("run " + sample("pcl_scans/milk.pcd") + " -o " + out_.string() +
                  " --no-complete --count 300 --set grasp.depth=2 -q"),
              0)
        << last_line_;
    const std::string resolved = read_text(out_ / "config.resolved.yaml", 1 << 20);
    EXPECT_NE(resolved.find("of its points are visible from"), std::string::npos) << resolved;
    const auto doc = read_json((out_ / "grasps.json").string());
    EXPECT_EQ(grasps_facing_the_camera(doc), 0);
    // The one visible side cannot be grasped: the reason says so.
    EXPECT_TRUE(doc["grasps"].empty());
    EXPECT_NE(doc["reason"].get<std::string>().find("half-space"), std::string::npos) << doc;
}

// One real range scan of the Stanford bunny, whose scanner position is unknown: an open sheet,
// so no grasp exists on it, but grasps are found where normals are wrong (before issue 14, 100
// were written). Its rays escape on both sides almost everywhere, so every point is doubtful and
// the run says why instead.
TEST_F(RunTest, OneOpenScanWithoutItsSensorGivesNoGraspAndSaysWhy) {
    ASSERT_EQ(run("run " + std::string(FCGRASP_SOURCE_DIR) +
                  "/tests/data/bunny_scans/bun045.pcd -o " + out_.string() + kSmall),
              0)
        << last_line_;
    const auto doc = check_outputs(out_);
    EXPECT_TRUE(doc["grasps"].empty());
    EXPECT_GT(doc["stats"]["filters"]["min_orientation_confidence"]["removed"].get<std::uint64_t>(),
              0u);
    EXPECT_NE(doc["reason"].get<std::string>().find("in doubt"), std::string::npos) << doc;
    const auto stages = read_json((out_ / "stages.json").string());
    for (const auto& st : stages["stages"]) {
        if (st["name"] != "orient_normals") continue;
        EXPECT_GT(st["doubtful"].get<double>(), 0.9 * st["points_out"].get<double>());
    }
}

TEST_F(RunTest, SmallScanKeepsEveryPointAndSaysSo) {
    ASSERT_EQ(run("run " + std::string(FCGRASP_SOURCE_DIR) + "/tests/data/pcl_scans/bun01.pcd -o " +
                  out_.string() + " --no-complete --set grasp.depth=2 -q"),
              0)
        << last_line_;
    const auto stages = read_json((out_ / "stages.json").string());
    const auto& last = stages["stages"].back();
    EXPECT_EQ(last["name"], "sample");
    EXPECT_EQ(last["kept_all"], 1.0);
    EXPECT_LT(last["points_out"].get<int>(), 1200);
    // A user's config keeps the rule: too few points for the count is an error.
    const std::string config =
        write_config("source: {type: pcd, path: " + std::string(FCGRASP_SOURCE_DIR) +
                     "/tests/data/pcl_scans/bun01.pcd}\nstages:\n  - estimate_normals: {k: 10}\n"
                     "  - orient_normals: {method: raycast}\n  - sample: {count: 1200}\n");
    EXPECT_EQ(run("run " + config + " -o " + (dir_ / "user").string() + " -q"), 2);
    EXPECT_NE(last_line_.find("sample: count = 1200 but only"), std::string::npos) << last_line_;
}

TEST_F(RunTest, DepthNotInMillimetresGivesAReasonAndItsScaleFixesIt) {
    const std::string root = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/open3d_rgbd/";
    const std::string args = "run " + root + "TUM_depth.png --intrinsics " + root +
                             "camera_primesense.json --count 200 --set grasp.depth=2 -q -o ";
    ASSERT_EQ(run(args + out_.string()), 0) << last_line_;
    const auto doc = read_json((out_ / "grasps.json").string());
    EXPECT_TRUE(doc["grasps"].empty());
    EXPECT_NE(doc["reason"].get<std::string>().find("--depth-scale 5000"), std::string::npos)
        << doc["reason"];
    // In 1/5000 m the frame is 1.5 to 9 m deep: the range keeps its near part.
    ASSERT_EQ(run(args + out_.string() + " --depth-scale 5000 --no-grasp"), 0) << last_line_;
    const auto stages = read_json((out_ / "stages.json").string());
    EXPECT_EQ(stages["stages"][0]["name"], "depth_range");
    EXPECT_GT(stages["stages"][0]["points_out"].get<int>(), 10000);
    const std::string resolved = read_text(out_ / "config.resolved.yaml", 1 << 20);
    EXPECT_NE(resolved.find("depth_scale: 0.0002"), std::string::npos) << resolved;
}

TEST_F(RunTest, EmptyStageIsAnErrorInAUsersConfig) {
    const std::string config = write_config(
        "source: {type: torus, count: 300}\nstages:\n"
        "  - crop_box: {min: [5, 5, 5], max: [6, 6, 6]}\n");
    EXPECT_EQ(run("run " + config + " -o " + out_.string() + " -q"), 2);
    EXPECT_NE(last_line_.find("crop_box: removed every point"), std::string::npos) << last_line_;
    // The same config asking for a reason ends with exit 0 and says why.
    const std::string reason = write_config(
        "source: {type: torus, count: 300}\nstages:\n"
        "  - crop_box: {min: [5, 5, 5], max: [6, 6, 6]}\n"
        "output: {empty_result: reason}\n");
    ASSERT_EQ(run("run " + reason + " -o " + out_.string() + " -q"), 0) << last_line_;
    const auto doc = read_json((out_ / "grasps.json").string());
    EXPECT_NE(doc["reason"].get<std::string>().find("crop_box: removed every point"),
              std::string::npos);
}

struct BadConfig {
    std::string yaml, expected;
};
class RunBadConfig : public RunTest, public ::testing::WithParamInterface<BadConfig> {};

TEST_P(RunBadConfig, ExitsTwoNamingTheProblemWithNoOutputs) {
    const std::string config = write_config(GetParam().yaml);
    const fs::path out = dir_ / "out";
    EXPECT_EQ(run("run " + config + " -o " + out.string() + " -q"), 2);
    EXPECT_EQ(last_line_.rfind("fcgrasp: error: ", 0), 0u) << last_line_;
    EXPECT_NE(last_line_.find(GetParam().expected), std::string::npos) << last_line_;
    EXPECT_FALSE(fs::exists(out / "points.pcd"));
    EXPECT_FALSE(fs::exists(out / "grasps.json"));
}

const std::string kTorus = "source: {type: torus, count: 200}\n";
INSTANTIATE_TEST_SUITE_P(
    Config, RunBadConfig,
    ::testing::Values(
        BadConfig{kTorus + "stages: [ {voxel: {}} ]\n", "unknown stage; known stages: crop_box"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leafsize: 1}} ]\n",
                  "voxel_downsample: unknown key 'leafsize'; known keys: leaf_size"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leaf_size: abc}} ]\n",
                  "voxel_downsample.leaf_size: expected number"},
        BadConfig{kTorus + "stages: [ {voxel_downsample: {leaf_size: -1}} ]\n", "voxel_downsample"},
        BadConfig{kTorus + "grasp: {half_angle_deg: 0}\n", "half_angle_deg"},
        BadConfig{kTorus + "grasp: {half_angle_deg: 90}\n", "half_angle_deg"},
        BadConfig{kTorus + "grasp: {depth: 0}\n", "depth"},
        BadConfig{kTorus + "grasp: {subdivision: 1}\n", "subdivision"},
        BadConfig{kTorus + "grasp: {halfangle: 10}\n", "grasp.halfangle: unknown key"},
        BadConfig{kTorus + "colour: red\n", "unknown top-level key 'colour'"},
        BadConfig{"source: {type: depth, depth: a.png}\n", "source.intrinsics"},
        BadConfig{"source: {type: pcd, path: missing.pcd}\n", "missing.pcd"},
        BadConfig{"source: {type: banana}\n", "source.type"},
        BadConfig{kTorus + "stages: [ {crop_box: {min: [5, 5, 5], max: [6, 6, 6]}} ]\n",
                  "crop_box"},
        BadConfig{kTorus + "stages: [ {orient_normals: {method: viewpoint}} ]\n", "orient_normals"},
        BadConfig{"source: {type: depth, depth: a.png, intrinsics: {fx: 0, fy: 1, cx: 1, cy: 1}}\n",
                  "intrinsics.fx"}));

// Issue 25: a real Kinect frame (a tissue box and a laptop on a carpet). Its objects are found on
// the floor and grasped one by one: every grasp rests on one object's points, the box is one of
// them (its centroid, from the cuboid fitted to its seen faces by
// scripts/real_frames/truth_kinect_box.py, is (0.194, 0.010, 0.946) m; the seen points' centroid
// lies in front of it, towards the camera), objects.png labels its pixels, and a pixel pick keeps
// it alone.
class KinectFrameObjects : public RunTest {
  protected:
    std::string frame() const {
        return std::string(FCGRASP_SOURCE_DIR) +
               "/tests/data/kinect_depth/frame_20121214T142255.814212_depth.tiff --intrinsics " +
               FCGRASP_SOURCE_DIR + "/tests/data/kinect_depth/frame_20121214T142255.814212.xml";
    }
    static constexpr const char* kFast =
        " --count 300 --set grasp.depth=2 --set grasp.output_grasps=10 "
        "--set grasp.samples_per_cell=4 --set grasp.time_budget_s=4 -q";
    /// The id of the object whose seen centroid is within 6 cm of the box's, or -1.
    static int box_id(const nlohmann::json& doc) {
        for (const auto& o : doc["objects"]) {
            const Eigen::Vector3d c(o["centroid"][0].get<double>(), o["centroid"][1].get<double>(),
                                    o["centroid"][2].get<double>());
            if ((c - Eigen::Vector3d(0.194, 0.010, 0.946)).norm() < 0.06) return o["id"].get<int>();
        }
        return -1;
    }
};

TEST_F(KinectFrameObjects, AreFoundAndGraspedApart) {
    ASSERT_EQ(run("run " + frame() + " -o " + out_.string() + kFast), 0) << last_line_;
    const auto doc = check_outputs(out_);
    ASSERT_EQ(doc["format"], "fcgrasp.grasps/2");
    const int box = box_id(doc);
    ASSERT_GT(box, 0) << doc["objects"];
    // No grasp mixes objects: its four points carry its object's id in points.pcd.
    const std::vector<float> object = pcd_field(out_ / "points.pcd", "object");
    ASSERT_FALSE(object.empty());
    std::size_t on_box = 0;
    for (const auto& g : doc["grasps"]) {
        for (const auto& i : g["indices"])
            EXPECT_EQ(static_cast<int>(object[i.get<std::size_t>()]), g["object"].get<int>());
        on_box += g["object"].get<int>() == box;
    }
    EXPECT_GT(on_box, 0u);
    // objects.png: 16-bit, the frame's size, the box's id under the box's pixel.
    const cv::Mat labels = cv::imread((out_ / "objects.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(labels.type(), CV_16UC1);
    ASSERT_EQ(labels.cols, 640);
    EXPECT_EQ(labels.at<std::uint16_t>(246, 428), box);
    for (const auto& o : doc["objects"])
        if (o["id"].get<int>() == box) {
            EXPECT_LE(o["pixel_box"][0].get<int>(), 428);
            EXPECT_GE(o["pixel_box"][2].get<int>(), 428);
            // A completion infers no more than the view supports.
            EXPECT_LE(o["points_inferred"].get<double>(),
                      0.6 * (o["points_inferred"].get<double>() + o["points_seen"].get<double>()));
        }
    // fcgrasp grasp on the multi-object points.pcd grasps each object apart too.
    const fs::path again = dir_ / "again.json";
    ASSERT_EQ(run("grasp " + (out_ / "points.pcd").string() + " -o " + again.string() +
                  " --depth 2 --samples-per-cell 4 --output-grasps 5 --time-budget-s 4 -q"),
              0)
        << last_line_;
    const auto regrasped = read_json(again.string());
    EXPECT_EQ(regrasped["format"], "fcgrasp.grasps/2");
    EXPECT_GT(regrasped["grasps"].size(), 0u);
    for (const auto& g : regrasped["grasps"])
        for (const auto& i : g["indices"])
            EXPECT_EQ(static_cast<int>(object[i.get<std::size_t>()]), g["object"].get<int>());
}

TEST_F(KinectFrameObjects, APixelPicksTheBoxAlone) {
    ASSERT_EQ(run("run " + frame() + " -o " + out_.string() + " --pick-pixel 428,246" + kFast), 0)
        << last_line_;
    const auto doc = check_outputs(out_);
    ASSERT_EQ(doc["objects"].size(), 1u);
    EXPECT_EQ(box_id(doc), doc["objects"][0]["id"].get<int>());
    EXPECT_GT(doc["grasps"].size(), 0u);
}

TEST_F(KinectFrameObjects, BadPicksAreRefusedAndSayWhy) {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--pick-pixel 700,10", "is outside the 640 x 480 image"},
        {"--pick-pixel 100,440", "is on the support plane (the table)"},
        {"--pick-pixel 12,3,4", "--pick-pixel: '12,3,4' must be U,V (column, row)"},
        {"--pick-pixel 428,246 --pick-point 0,0,1", "give --pick-pixel or --pick-point"},
        {"--pick-point 0,0,0.2", "is on no object"},
        {"--max-objects 0", "--max-objects: = 0 must be >= 1"},
        {"--object-mask /nonexistent.png", "no such file (--object-mask)"},
    };
    for (const auto& [option, message] : cases) {
        EXPECT_EQ(run("run " + frame() + " -o " + out_.string() + " " + option + kFast), 2)
            << option;
        EXPECT_NE(last_line_.find(message), std::string::npos) << option << ": " << last_line_;
        EXPECT_FALSE(fs::exists(out_ / "grasps.json")) << option;
    }
}

}  // namespace
}  // namespace fcgrasp
