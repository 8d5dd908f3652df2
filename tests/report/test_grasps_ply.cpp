// The grasps PLY, on grasps planned on a small torus: parsed back and compared with the document.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "io/grasp_json.hpp"
#include "pipeline/sources/torus.hpp"
#include "report/colours.hpp"
#include "report/grasps_ply.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

/// 300 torus points and the document of a shallow search on them (deterministic: seeded).
struct Planned {
    SurfacePoints points;
    nlohmann::json doc;
};

const Planned& planned() {
    static const Planned p = [] {
        TorusParams tp;
        tp.count = 300;
        Planned out;
        out.points = sample_torus(tp);
        PlanParams plan;
        plan.search.depth = 2;
        plan.search.samples_per_cell = 4;
        plan.output_grasps = 20;
        // The search's grasps only, each with a concurrency point (the null case is made below).
        plan.refine.enabled = false;
        out.doc = grasps_document(out.points, plan, plan_grasps(out.points, plan));
        return out;
    }();
    return p;
}

class GraspsPly : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_ply_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    bool only_file_is(const std::string& name) const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
        return names == std::vector<std::string>{name};
    }
    fs::path dir_;
};

/// A PLY as written by write_grasps_ply, parsed back.
struct Ply {
    std::size_t header_vertices = 0, header_edges = 0;
    std::vector<std::string> properties;
    std::vector<std::array<double, 9>> vertices;  ///< x y z nx ny nz red green blue
    std::vector<std::array<long, 5>> edges;       ///< vertex1 vertex2 red green blue
};

Ply read_ply(const std::string& path) {
    std::ifstream in(path);
    Ply ply;
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "ply");
    std::getline(in, line);
    EXPECT_EQ(line, "format ascii 1.0");
    while (std::getline(in, line) && line != "end_header") {
        std::istringstream s(line);
        std::string word, element;
        s >> word;
        if (word == "element") {
            std::size_t n = 0;
            s >> element >> n;
            (element == "vertex" ? ply.header_vertices : ply.header_edges) = n;
            EXPECT_TRUE(element == "vertex" || element == "edge") << element;
        } else if (word == "property") {
            ply.properties.push_back(line);
        } else {
            EXPECT_EQ(word, "comment");
        }
    }
    EXPECT_EQ(line, "end_header");
    for (std::size_t i = 0; i < ply.header_vertices && std::getline(in, line); ++i) {
        std::istringstream s(line);
        std::array<double, 9> v{};
        for (double& x : v) s >> x;
        EXPECT_FALSE(s.fail()) << line;
        ply.vertices.push_back(v);
    }
    for (std::size_t i = 0; i < ply.header_edges && std::getline(in, line); ++i) {
        std::istringstream s(line);
        std::array<long, 5> e{};
        for (long& x : e) s >> x;
        EXPECT_FALSE(s.fail()) << line;
        ply.edges.push_back(e);
    }
    EXPECT_FALSE(std::getline(in, line) && !line.empty()) << "trailing data: " << line;
    return ply;
}

TEST_F(GraspsPly, HoldsThePointsTheBestContactsAndTheLinesOfForce) {
    const Planned& p = planned();
    const std::size_t n = p.points.size();
    write_grasps_ply(path("g.ply"), p.points.positions, p.points.normals, p.doc, 3);
    EXPECT_TRUE(only_file_is("g.ply"));  // the temporary was renamed, not left behind
    const Ply ply = read_ply(path("g.ply"));
    ASSERT_EQ(ply.header_vertices, n + 3 * 5);
    ASSERT_EQ(ply.header_edges, 3u * 4);
    ASSERT_EQ(ply.vertices.size(), ply.header_vertices);
    ASSERT_EQ(ply.edges.size(), ply.header_edges);
    EXPECT_EQ(ply.properties.size(), 9u + 5u);
    for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
            EXPECT_NEAR(ply.vertices[i][a], p.points.positions[i][a], 1e-7);
            EXPECT_EQ(ply.vertices[i][6 + a], 150);
        }
    for (std::size_t g = 0; g < 3; ++g) {
        const nlohmann::json& grasp = p.doc["grasps"][g];
        const std::size_t first = n + 5 * g;
        for (int k = 0; k < 4; ++k) {
            const auto& v = ply.vertices[first + k];
            for (int a = 0; a < 3; ++a) {
                EXPECT_NEAR(v[a], grasp["positions"][k][a].get<double>(), 1e-7);
                EXPECT_EQ(v[6 + a], finger_colour_rgb(k)[a]);
            }
            const auto& e = ply.edges[4 * g + k];
            EXPECT_EQ(e[0], static_cast<long>(first + k));
            EXPECT_EQ(e[1], static_cast<long>(first + 4));
            for (int a = 0; a < 3; ++a) EXPECT_EQ(e[2 + a], finger_colour_rgb(k)[a]);
        }
        for (int a = 0; a < 3; ++a)
            EXPECT_NEAR(ply.vertices[first + 4][a], grasp["concurrency_point"][a].get<double>(),
                        1e-7);
    }
    for (const auto& e : ply.edges) {
        EXPECT_GE(e[0], 0);
        EXPECT_LT(e[1], static_cast<long>(ply.vertices.size()));
    }
}

TEST_F(GraspsPly, CountsFollowBestAndMissingConcurrencyPoints) {
    const Planned& p = planned();
    const std::size_t n = p.points.size();
    const std::size_t all = p.doc["grasps"].size();
    write_grasps_ply(path("all.ply"), p.points.positions, p.points.normals, p.doc, 1000);
    Ply ply = read_ply(path("all.ply"));
    EXPECT_EQ(ply.header_vertices, n + 5 * all);
    EXPECT_EQ(ply.header_edges, 4 * all);

    write_grasps_ply(path("none.ply"), p.points.positions, p.points.normals, p.doc, 0);
    ply = read_ply(path("none.ply"));
    EXPECT_EQ(ply.header_vertices, n);
    EXPECT_EQ(ply.header_edges, 0u);

    nlohmann::json doc = p.doc;
    doc["grasps"][0]["concurrency_point"] = nullptr;
    write_grasps_ply(path("null.ply"), p.points.positions, p.points.normals, doc, 2);
    ply = read_ply(path("null.ply"));
    EXPECT_EQ(ply.header_vertices, n + 4 + 5);
    ASSERT_EQ(ply.header_edges, 4u);
    EXPECT_EQ(ply.edges[0][0], static_cast<long>(n + 4));
    EXPECT_EQ(ply.edges[0][1], static_cast<long>(n + 8));

    EXPECT_THROW(write_grasps_ply(path("bad.ply"), p.points.positions, p.points.normals, p.doc, -1),
                 InputError);
    EXPECT_FALSE(fs::exists(path("bad.ply")));
}

}  // namespace
}  // namespace fcgrasp
