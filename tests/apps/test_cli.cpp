// End-to-end tests of build/bin/fcgrasp: outputs, exit codes and error lines.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "grasp/force_closure.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"
#include "pipeline/sources/analytic.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

struct CliRun {
    int code;
    std::string err;  ///< stderr
    std::string last_line() const {
        std::istringstream s(err);
        std::string line, last;
        while (std::getline(s, line))
            if (!line.empty()) last = line;
        return last;
    }
};

/// Runs the binary; its stderr goes to a file of the calling test's own folder (ctest runs tests
/// in parallel).
CliRun run_cli(const std::string& args) {
    const fs::path err =
        fs::path(::testing::TempDir()) / ("fcgrasp_stderr_" + std::to_string(::getpid()) + ".txt");
    const std::string cmd =
        std::string(FCGRASP_BINARY) + " " + args + " 2>" + err.string() + " >/dev/null";
    const int status = std::system(cmd.c_str());
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text.str()};
}

class CliTest : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        for (char& c : name)
            if (c == '/') c = '_';
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_cli_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        TorusParams tp;
        tp.count = 300;
        write_surface_points_pcd(path("torus.pcd"), sample_torus(tp));
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    void write(const std::string& name, const std::string& text) const {
        std::ofstream(path(name)) << text;
    }
    fs::path dir_;
};

TEST_F(CliTest, SampleWritesTheAnalyticShapesWithTheirParameters) {
    ASSERT_EQ(run_cli("sample ellipsoid --semi-axes 0.1 0.05 0.02 --count 50 --seed 4 -o " +
                      path("e.pcd"))
                  .code,
              0);
    EllipsoidParams e;
    e.semi_axes_m = {0.1, 0.05, 0.02};
    const SurfacePoints want = sample_ellipsoid(e, 50, 4),
                        got = read_surface_points_pcd(path("e.pcd"));
    ASSERT_EQ(got.size(), 50u);
    for (std::size_t i = 0; i < got.size(); ++i)  // the PCD holds float32
        EXPECT_LT((got.positions[i] - want.positions[i]).norm(), 1e-7);
    for (const char* shape : {"rounded_box --radius 0.005", "bent_tube --bend-deg 90"})
        EXPECT_EQ(run_cli(std::string("sample ") + shape + " --count 20 -o " + path("s.pcd")).code,
                  0)
            << shape;
    const CliRun bad = run_cli("sample bent_tube --bend-deg 400 -o " + path("bad.pcd"));
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("bend_deg"), std::string::npos) << bad.err;
    const CliRun unknown = run_cli("sample cube -o " + path("bad.pcd"));
    EXPECT_EQ(unknown.code, 2);
    EXPECT_NE(unknown.err.find("cube: is neither a shape (torus, ellipsoid"), std::string::npos)
        << unknown.err;
    EXPECT_FALSE(fs::exists(path("bad.pcd")));
}

TEST_F(CliTest, GraspWritesRankedVerifiedGrasps) {
    const CliRun r = run_cli("grasp " + path("torus.pcd") + " -o " + path("g.json") +
                             " --depth 2 --output-grasps 50 -q");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto doc = read_json(path("g.json"));
    EXPECT_EQ(doc["format"], "fcgrasp.grasps/1");
    EXPECT_EQ(doc["units"], "m");
    EXPECT_EQ(doc["parameters"]["half_angle_deg"], 10.0);
    const auto& grasps = doc["grasps"];
    ASSERT_EQ(grasps.size(), 50u);
    EXPECT_GE(doc["stats"]["num_grasps"].get<std::uint64_t>(), 50u);
    ForceClosureParams fc;
    WrenchFrame frame;
    double previous = 1e9;
    for (const auto& g : grasps) {
        std::array<Eigen::Vector3d, 4> x, n;
        for (int k = 0; k < 4; ++k) {
            for (int a = 0; a < 3; ++a) {
                x[k][a] = g["positions"][k][a].get<double>();
                n[k][a] = g["normals"][k][a].get<double>();
            }
        }
        EXPECT_TRUE(test_force_closure(x, n, frame, fc).force_closure);
        const double eps = g["epsilon"].get<double>();
        EXPECT_LE(eps, previous);
        EXPECT_GT(eps, 0.0);
        previous = eps;
        // The search's grasps have a concurrent equilibrium; random and refined ones may not.
        const std::string origin = g["origin"].get<std::string>();
        EXPECT_TRUE(origin == "search" || origin == "random" || origin == "refined") << origin;
        if (origin == "search") {
            EXPECT_TRUE(g["concurrency_point"].is_array());
        }
        // The exact test's equilibrium: balanced forces and torques, Σ |f| = 1, inside the cones.
        Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
        double total = 0.0;
        for (int k = 0; k < 4; ++k) {
            const Eigen::Vector3d f(g["forces"][k][0].get<double>(),
                                    g["forces"][k][1].get<double>(),
                                    g["forces"][k][2].get<double>());
            force += f;
            torque += x[k].cross(f);
            total += f.norm();
            EXPECT_GE(f.normalized().dot(n[k].normalized()), std::cos(10.0 * M_PI / 180.0) - 1e-9);
        }
        EXPECT_NEAR(total, 1.0, 1e-9);
        EXPECT_LT(force.norm(), 1e-9);
        EXPECT_LT(torque.norm(), 1e-9);
    }
    EXPECT_EQ(run_cli("verify " + path("g.json")).code, 0);
}

/// A 300-point torus as an ASCII PCD with one more float field `field`, valued by `value(i, p)`.
std::string torus_pcd_with(
    const std::string& field,
    const std::function<double(std::size_t, const Eigen::Vector3d&)>& value) {
    TorusParams tp;
    tp.count = 300;
    const SurfacePoints torus = sample_torus(tp);
    std::ostringstream pcd;
    pcd << "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z " << field << "\n"
        << "SIZE 4 4 4 4 4 4 4\nTYPE F F F F F F F\nCOUNT 1 1 1 1 1 1 1\nWIDTH 300\nHEIGHT 1\n"
        << "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 300\nDATA ascii\n";
    pcd.precision(9);
    for (std::size_t i = 0; i < torus.size(); ++i) {
        const Eigen::Vector3d& p = torus.positions[i];
        const Eigen::Vector3d& n = torus.normals[i];
        pcd << p.x() << " " << p.y() << " " << p.z() << " " << n.x() << " " << n.y() << " " << n.z()
            << " " << value(i, p) << "\n";
    }
    return pcd.str();
}

// A PCD with orient_normals' orientation_confidence field (as points.pcd of fcgrasp run): grasps
// on points below --min-orientation-confidence are dropped and counted; 0 turns the filter off.
TEST_F(CliTest, GraspHonoursTheOrientationConfidenceField) {
    const std::string pcd =
        torus_pcd_with("orientation_confidence",
                       [](std::size_t i, const auto&) { return i % 4 == 0 ? 0.2 : 0.9; });
    write("confidence.pcd", pcd);
    const std::string common = " --depth 2 --samples-per-cell 4 --output-grasps 30 -q";
    ASSERT_EQ(run_cli("grasp " + path("confidence.pcd") + " -o " + path("kept.json") + common).code,
              0);
    ASSERT_EQ(run_cli("grasp " + path("confidence.pcd") + " -o " + path("all.json") + common +
                      " --min-orientation-confidence 0")
                  .code,
              0);
    const auto kept = read_json(path("kept.json"));
    const auto all = read_json(path("all.json"));
    EXPECT_EQ(kept["stats"]["filters"]["min_orientation_confidence"]["value"], 0.5);
    EXPECT_GT(kept["stats"]["filters"]["min_orientation_confidence"]["removed"].get<int>(), 0);
    EXPECT_EQ(all["stats"]["filters"]["min_orientation_confidence"]["removed"].get<int>(), 0);
    ASSERT_GT(kept["grasps"].size(), 0u);
    for (const auto& g : kept["grasps"])
        for (int k = 0; k < 4; ++k) EXPECT_NE(g["indices"][k].get<int>() % 4, 0);
    bool touches = false;
    for (const auto& g : all["grasps"])
        for (int k = 0; k < 4; ++k) touches |= g["indices"][k].get<int>() % 4 == 0;
    EXPECT_TRUE(touches);
    // A field of that name that is not one float32 is refused, naming it.
    std::string bad = pcd;
    bad.replace(bad.find("TYPE F F F F F F F"), 18, "TYPE F F F F F F U");
    write("bad.pcd", bad);
    const CliRun r = run_cli("grasp " + path("bad.pcd") + " -o " + path("bad.json") + common);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.last_line().find("orientation_confidence must be one float32"), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(path("bad.json")));
}

// A PCD with the observed field of a completed single view: grasps say which contacts are
// observed, and --min-observed-contacts drops those resting on too few.
TEST_F(CliTest, GraspKeepsTheObservedField) {
    // The half with y < 0 "inferred".
    write("observed.pcd", torus_pcd_with("observed", [](std::size_t, const Eigen::Vector3d& p) {
              return p.y() < 0 ? 0.0 : 1.0;
          }));
    const std::string common = " --depth 2 --samples-per-cell 4 --output-grasps 30 -q";
    for (const int min_observed : {1, 4}) {
        SCOPED_TRACE(min_observed);
        const std::string out = path("g" + std::to_string(min_observed) + ".json");
        ASSERT_EQ(run_cli("grasp " + path("observed.pcd") + " -o " + out + common +
                          " --min-observed-contacts " + std::to_string(min_observed))
                      .code,
                  0);
        const auto doc = read_json(out);
        ASSERT_GT(doc["grasps"].size(), 0u);
        EXPECT_GT(doc["stats"]["filters"]["min_observed_contacts"]["removed"].get<int>(), 0);
        for (const auto& g : doc["grasps"]) {
            int inferred = 0;
            for (int k = 0; k < 4; ++k) {
                const bool seen = g["positions"][k][1].get<double>() >= 0;
                EXPECT_EQ(g["observed"][k].get<bool>(), seen);
                inferred += seen ? 0 : 1;
            }
            EXPECT_EQ(g["num_inferred"].get<int>(), inferred);
            EXPECT_LE(inferred, 4 - min_observed);
        }
    }
}

TEST_F(CliTest, RandomMethodIsDeterministicForMaxTests) {
    const std::string common =
        "grasp " + path("torus.pcd") + " --method random --max-tests 20000 -q";
    ASSERT_EQ(run_cli(common + " --threads 1 -o " + path("a.json")).code, 0);
    ASSERT_EQ(run_cli(common + " --threads 2 -o " + path("b.json")).code, 0);
    const auto a = read_json(path("a.json")), b = read_json(path("b.json"));
    EXPECT_EQ(a["grasps"], b["grasps"]);
    EXPECT_EQ(a["stats"]["tests"], 20000);
    EXPECT_GT(a["stats"]["num_grasps"].get<int>(), 0);
}

TEST_F(CliTest, VerifyFailsWithExit3OnABadGrasp) {
    ASSERT_EQ(run_cli("grasp " + path("torus.pcd") + " -o " + path("g.json") +
                      " --depth 1 --output-grasps 5 -q")
                  .code,
              0);
    auto doc = read_json(path("g.json"));
    // All four normals turned to +z: the cones then lie in one half-space.
    for (auto& n : doc["grasps"][2]["normals"]) n = {0.0, 0.0, 1.0};
    write_json_atomically(path("bad.json"), doc);
    const CliRun r = run_cli("verify " + path("bad.json"));
    EXPECT_EQ(r.code, 3);
    EXPECT_NE(r.last_line().find("grasps[2]"), std::string::npos) << r.err;
}

TEST_F(CliTest, HalfSpaceNormalsGiveAnEmptyListWithAReason) {
    // A cap of a sphere (a single view of it): all inward normals within 60° of -z.
    SurfacePoints cap;
    for (int i = 0; i < 400; ++i) {
        const double u = (i + 0.5) / 400.0, phi = 2.399963 * i;
        const double z = 0.5 + 0.5 * u, r = std::sqrt(1 - z * z);
        const Eigen::Vector3d p(r * std::cos(phi), r * std::sin(phi), z);
        cap.positions.push_back(0.05 * p);
        cap.normals.push_back(-p);
    }
    write_surface_points_pcd(path("cap.pcd"), cap);
    ASSERT_EQ(run_cli("grasp " + path("cap.pcd") + " -o " + path("g.json") + " -q").code, 0);
    const auto doc = read_json(path("g.json"));
    EXPECT_TRUE(doc["grasps"].empty());
    EXPECT_NE(doc["reason"].get<std::string>().find("half-space"), std::string::npos)
        << doc["reason"];
}

TEST_F(CliTest, MuIsTheTangentOfTheHalfAngle) {
    ASSERT_EQ(run_cli("grasp " + path("torus.pcd") + " -o " + path("g.json") +
                      " --mu 0.5 --depth 1 --output-grasps 1 -q")
                  .code,
              0);
    EXPECT_NEAR(read_json(path("g.json"))["parameters"]["half_angle_deg"].get<double>(),
                std::atan(0.5) * 180 / M_PI, 1e-12);
}

TEST_F(CliTest, TimeBudgetAutoIsTheRunsDefaultAndBoundedWorkIsReproducible) {
    // auto: no limit at 300 points (the default work bound, max_sample_members 24, bounds it).
    const std::string common = " --depth 2 --output-grasps 10 -q --time-budget-s auto";
    ASSERT_EQ(run_cli("grasp " + path("torus.pcd") + " -o " + path("a.json") + common).code, 0);
    ASSERT_EQ(
        run_cli("grasp " + path("torus.pcd") + " -o " + path("b.json") + common + " --threads 1")
            .code,
        0);
    const auto a = read_json(path("a.json")), b = read_json(path("b.json"));
    EXPECT_EQ(a["parameters"]["time_budget_auto"], true);
    EXPECT_EQ(a["parameters"]["max_sample_members"], 24);
    EXPECT_EQ(a["parameters"]["time_budget_s"], 0.0);
    EXPECT_EQ(a["grasps"], b["grasps"]);  // the same on one thread as on all
}

struct BadCase {
    std::string args;      ///< with {dir} for the test folder
    std::string expected;  ///< part of the last stderr line
};

class CliBadInput : public CliTest, public ::testing::WithParamInterface<BadCase> {};

TEST_P(CliBadInput, ExitsTwoWithOneLineNoOutput) {
    write("nan.pcd",
          "VERSION .7\nFIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\nTYPE F F F F F "
          "F\nCOUNT 1 1 1 1 1 1\nWIDTH 4\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA "
          "ascii\n0 0 0 1 0 0\n1 0 0 1 0 0\nnan 1 0 1 0 0\n0 0 1 1 0 0\n");
    write("nonormals.pcd",
          "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4\nHEIGHT "
          "1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n");
    std::string args = GetParam().args;
    for (std::size_t at; (at = args.find("{dir}")) != std::string::npos;)
        args.replace(at, 5, dir_.string());
    const CliRun r = run_cli(args + " -o " + path("out.json"));
    EXPECT_EQ(r.code, 2) << r.err;
    const std::string last = r.last_line();
    EXPECT_EQ(last.rfind("fcgrasp: error: ", 0), 0u) << last;
    EXPECT_NE(last.find(GetParam().expected), std::string::npos) << last;
    EXPECT_FALSE(fs::exists(path("out.json")));
}

INSTANTIATE_TEST_SUITE_P(
    Grasp, CliBadInput,
    ::testing::Values(BadCase{"grasp {dir}/missing.pcd", "missing.pcd"},
                      BadCase{"grasp {dir}/nan.pcd", "nan.pcd"},
                      BadCase{"grasp {dir}/nonormals.pcd", "normal_x"},
                      BadCase{"grasp {dir}/torus.pcd --half-angle-deg 0", "half_angle_deg"},
                      BadCase{"grasp {dir}/torus.pcd --half-angle-deg 90", "half_angle_deg"},
                      BadCase{"grasp {dir}/torus.pcd --mu -1", "mu"},
                      BadCase{"grasp {dir}/torus.pcd --depth 0", "depth"},
                      BadCase{"grasp {dir}/torus.pcd --subdivision 1", "subdivision"},
                      BadCase{"grasp {dir}/torus.pcd --samples-per-cell 0", "samples_per_cell"},
                      BadCase{"grasp {dir}/torus.pcd --cube-scale 0.5", "cube_scale"},
                      BadCase{"grasp {dir}/torus.pcd --method foo", "method"},
                      BadCase{"grasp {dir}/torus.pcd --method random", "method"},
                      BadCase{"grasp {dir}/torus.pcd --enumeration foo", "enumeration"},
                      BadCase{"grasp {dir}/torus.pcd --mu 0.2 --half-angle-deg 10", "usage"},
                      BadCase{"grasp {dir}/torus.pcd --depth x", "usage"},
                      BadCase{"grasp {dir}/torus.pcd --time-budget-s soon", "time-budget-s"},
                      BadCase{"grasp {dir}/torus.pcd --time-budget-s -1", "time-budget-s"},
                      BadCase{"grasp {dir}/torus.pcd --max-sample-members 3",
                              "max_sample_members"}));

// The Allegro hand (issue 27) end to end: `fcgrasp grasp --hand allegro_right` on a 6 cm sphere
// writes only grasps with a feasible configuration, the document names the hand, and
// `fcgrasp verify` re-checks every configuration (kinematics, limits, collisions with the points).
TEST_F(CliTest, HandWritesFeasibleConfigurationsThatVerifyRechecks) {
    EllipsoidParams sphere;
    sphere.semi_axes_m = {0.03, 0.03, 0.03};
    write_surface_points_pcd(path("points.pcd"), sample_ellipsoid(sphere, 600, 3));
    const CliRun r = run_cli("grasp " + path("points.pcd") + " -o " + path("grasps.json") +
                             " --hand allegro_right --output-grasps 10 --depth 3 -q");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json doc = read_json(path("grasps.json"));
    EXPECT_EQ(doc["hand"]["name"], "allegro_right");
    EXPECT_EQ(doc["hand"]["joint_names"].size(), 16u);
    EXPECT_EQ(doc["hand"]["tips"][3], "link_15.0_tip");
    ASSERT_EQ(doc["grasps"].size(), 10u);
    for (const auto& g : doc["grasps"]) {
        EXPECT_TRUE(g["hand"]["feasible"].get<bool>());
        EXPECT_EQ(g["hand"]["joints"].size(), 16u);
        EXPECT_EQ(g["hand"]["palm_pose"].size(), 7u);
        EXPECT_LE(g["hand"]["tip_error"].get<double>(), 1e-3);
    }
    EXPECT_GE(doc["stats"]["hand"]["feasible"].get<int>(), 10);
    EXPECT_GT(doc["stats"]["hand"]["max_span"].get<double>(), 0.1);  // derived from the hand
    const CliRun v = run_cli("verify " + path("grasps.json"));
    EXPECT_EQ(v.code, 0) << v.err;
    // A configuration moved by 5 mm is caught.
    nlohmann::json bad = doc;
    bad["grasps"][0]["hand"]["palm_pose"][0] =
        bad["grasps"][0]["hand"]["palm_pose"][0].get<double>() + 0.005;
    write_json_atomically(path("grasps.json"), bad);
    const CliRun w = run_cli("verify " + path("grasps.json"));
    EXPECT_EQ(w.code, 3) << w.err;
    EXPECT_NE(w.last_line().find("grasps[0].hand fails its re-check"), std::string::npos)
        << w.last_line();
}

TEST_F(CliTest, BadHandsAreRefusedNamingTheHand) {
    const CliRun a =
        run_cli("grasp " + path("torus.pcd") + " -o " + path("out.json") + " --hand no_such_hand");
    EXPECT_EQ(a.code, 2);
    EXPECT_NE(a.last_line().find("hand: 'no_such_hand' is neither a shipped hand (allegro_right)"),
              std::string::npos)
        << a.last_line();
    const CliRun b = run_cli("grasp " + path("torus.pcd") + " -o " + path("out.json") +
                             " --require-hand-feasible true");
    EXPECT_EQ(b.code, 2);
    EXPECT_NE(b.last_line().find("require-hand-feasible: = true needs --hand"), std::string::npos)
        << b.last_line();
    write("bad.yaml", "source: {type: pcd, path: torus.pcd}\nhand: {urdf: missing.urdf}\n");
    const CliRun c = run_cli("run " + path("bad.yaml") + " -o " + path("out"));
    EXPECT_EQ(c.code, 2);
    EXPECT_NE(c.last_line().find("missing.urdf"), std::string::npos) << c.last_line();
    write("tips.yaml",
          "source: {type: pcd, path: torus.pcd}\nhand: {name: allegro_right, tips: [a, b]}\n");
    const CliRun d = run_cli("run " + path("tips.yaml") + " -o " + path("out"));
    EXPECT_EQ(d.code, 2);
    EXPECT_NE(d.last_line().find("hand.tips: has 2 links; give four fingertip link names"),
              std::string::npos)
        << d.last_line();
    EXPECT_FALSE(fs::exists(path("out.json")));
    EXPECT_FALSE(fs::exists(path("out")));
}

}  // namespace
}  // namespace fcgrasp
