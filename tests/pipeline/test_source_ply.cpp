// `source: {type: ply | pcd, path: X.ply}`: a PLY with faces is a mesh (sampled by area, inward
// normals from the winding), a PLY without faces is a scan.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/source.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

const std::string kDuck = std::string(FCGRASP_SOURCE_DIR) + "/samples/duck.ply";

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ =
            fs::temp_directory_path() / ("fcgrasp_test_source_ply_" + std::to_string(::getpid()) +
                                         "_" + std::to_string(counter++));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string write(const std::string& name, const std::string& content) const {
        const std::string path = (dir_ / name).string();
        std::ofstream(path, std::ios::binary) << content;
        return path;
    }

  private:
    fs::path dir_;
};

// The box [0,2] x [0,1] x [0,1] (vertex i: x = 2·bit 0, y = bit 1, z = bit 2), quads wound
// counter-clockwise seen from outside; `reversed` winds them the other way.
std::string box_ply(bool reversed) {
    const std::array<std::array<int, 4>, 6> quads = {{
        {0, 2, 3, 1},
        {4, 5, 7, 6},
        {0, 1, 5, 4},
        {2, 6, 7, 3},
        {0, 4, 6, 2},
        {1, 3, 7, 5},
    }};
    std::ostringstream out;
    out << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
        << "property float z\nelement face 6\nproperty list uchar int vertex_indices\n"
        << "end_header\n";
    for (int i = 0; i < 8; ++i)
        out << 2 * (i & 1) << " " << ((i >> 1) & 1) << " " << (i >> 2) << "\n";
    for (const auto& q : quads) {
        if (reversed) {
            out << "4 " << q[0] << " " << q[3] << " " << q[2] << " " << q[1] << "\n";
        } else {
            out << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
        }
    }
    return out.str();
}

const char* kPointsPly =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
    "0.5 0 0\n0 0.25 0\n0 0 2\n";

YAML::Node source_of(const std::string& text) { return YAML::Load(text); }

bool in_box(const Eigen::Vector3d& p) {
    const double e = 1e-9;
    return p.x() > -e && p.x() < 2 + e && p.y() > -e && p.y() < 1 + e && p.z() > -e &&
           p.z() < 1 + e;
}

void expect_inward_box_points(const Cloud& cloud, std::size_t count) {
    ASSERT_EQ(cloud.size(), count);
    ASSERT_TRUE(cloud.has_normals());
    EXPECT_TRUE(cloud.normals_inward);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Eigen::Vector3d p = cloud.positions[i].cast<double>();
        const Eigen::Vector3d n = cloud.normals[i].cast<double>();
        ASSERT_TRUE(in_box(p)) << p.transpose();
        const double to_surface = std::min({p.x(), 2 - p.x(), p.y(), 1 - p.y(), p.z(), 1 - p.z()});
        ASSERT_NEAR(to_surface, 0.0, 1e-6) << p.transpose();
        ASSERT_NEAR(n.norm(), 1.0, 1e-6);  // a float32 normal
        EXPECT_TRUE(in_box(p + 0.01 * n)) << p.transpose() << " normal " << n.transpose();
        EXPECT_FALSE(in_box(p - 0.01 * n)) << p.transpose() << " normal " << n.transpose();
    }
}

TEST(SourcePly, PlyWithFacesIsSampledAsAMeshWithInwardNormals) {
    TempDir tmp;
    for (const bool reversed : {false, true}) {
        SCOPED_TRACE(reversed);
        const std::string path = tmp.write("box.ply", box_ply(reversed));
        for (const std::string type : {"ply", "pcd"}) {
            SCOPED_TRACE(type);
            const YAML::Node source =
                source_of("{type: " + type + ", path: '" + path + "', count: 500, seed: 3}");
            EXPECT_TRUE(source_is_mesh(source));
            const SourceResult r = load_source(source);
            expect_inward_box_points(r.cloud, 500);
            EXPECT_EQ(r.dropped_degenerate_faces, 0u);
            EXPECT_EQ(r.empty_reason, "");
        }
    }
    // Without count, the mesh source's default.
    const std::string path = tmp.write("box.ply", box_ply(false));
    EXPECT_EQ(load_source(source_of("{type: ply, path: '" + path + "'}")).cloud.size(),
              static_cast<std::size_t>(MeshSampleParams{}.count));
}

TEST(SourcePly, DuckPlyIsTheSameAsTheMeshSource) {
    const YAML::Node as_ply =
        source_of("{type: ply, path: '" + kDuck + "', units: mm, count: 400, seed: 9}");
    const YAML::Node as_mesh =
        source_of("{type: mesh, path: '" + kDuck + "', units: mm, count: 400, seed: 9}");
    const Cloud a = load_source(as_ply).cloud;
    const Cloud b = load_source(as_mesh).cloud;
    ASSERT_EQ(a.size(), 400u);
    EXPECT_TRUE(a.normals_inward);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.normals, b.normals);
    // And the same as sampling the loaded mesh directly.
    const SurfacePoints direct = sample_mesh_surface(load_mesh(kDuck, 0.001), {400, 9});
    // The cloud holds the sample's float32 values.
    EXPECT_EQ(a.positions, to_float(direct.positions));
    EXPECT_EQ(a.normals, to_float(direct.normals));
}

TEST(SourcePly, PlyWithoutFacesIsAScan) {
    TempDir tmp;
    const std::string path = tmp.write("points.ply", kPointsPly);
    const YAML::Node source = source_of("{type: ply, path: '" + path + "'}");
    EXPECT_FALSE(source_is_mesh(source));
    const SourceResult r = load_source(source);
    ASSERT_EQ(r.cloud.size(), 3u);
    EXPECT_FALSE(r.cloud.has_normals());
    EXPECT_EQ(r.cloud.positions[0], Eigen::Vector3f(0.5f, 0.0f, 0.0f));
    EXPECT_EQ(r.cloud.positions[1], Eigen::Vector3f(0.0f, 0.25f, 0.0f));
    EXPECT_EQ(r.cloud.positions[2], Eigen::Vector3f(0.0f, 0.0f, 2.0f));
    // A scan keeps the scan keys (here a pose), which a mesh would refuse.
    const SourceResult posed =
        load_source(source_of("{type: ply, path: '" + path + "', pose: [1, 0, 0, 0, 0, 0, 1]}"));
    EXPECT_EQ(posed.cloud.positions[0], Eigen::Vector3f(1.5f, 0.0f, 0.0f));
}

TEST(SourcePly, ScanKeysOnAMeshPlyAreRefusedByName) {
    TempDir tmp;
    const std::string path = tmp.write("box.ply", box_ply(false));
    try {
        load_source(source_of("{type: ply, path: '" + path + "', pose: [0, 0, 0, 0, 0, 0, 1]}"));
        ADD_FAILURE() << "pose on a mesh accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "source.pose");
        EXPECT_EQ(e.message(),
                  "unknown key for a PLY with faces, which is read as a mesh; known keys: count, "
                  "path, seed, type, units");
    }
}

TEST(SourcePly, MeshPlyAmongScansIsRefused) {
    TempDir tmp;
    const std::string mesh = tmp.write("box.ply", box_ply(false));
    const std::string points = tmp.write("points.ply", kPointsPly);
    try {
        load_source(
            source_of("{type: ply, scans: [{path: '" + points + "'}, {path: '" + mesh + "'}]}"));
        ADD_FAILURE() << "a mesh among scans accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), mesh);
        EXPECT_NE(e.message().find("is a PLY with faces"), std::string::npos) << e.message();
    }
}

TEST(SourcePly, ZeroAreaMeshGivesAnEmptyCloudWithAReason) {
    TempDir tmp;
    const std::string path = tmp.write(
        "flat.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n3 0 0 1\n");
    const SourceResult r = load_source(source_of("{type: ply, path: '" + path + "'}"));
    EXPECT_EQ(r.cloud.size(), 0u);
    EXPECT_EQ(r.dropped_degenerate_faces, 2u);
    EXPECT_EQ(r.empty_reason, "all 2 faces of " + path + " have zero area");
}

TEST(SourcePly, FaceIndexPastTheVertexListNamesTheFileAndFace) {
    TempDir tmp;
    const std::string path = tmp.write(
        "bad.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
    try {
        load_source(source_of("{type: ply, path: '" + path + "'}"));
        ADD_FAILURE() << "bad index accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), path);
        EXPECT_EQ(e.message(),
                  "line 13: face 0 indexes vertex 3 but there are 3 vertices (valid: 0 to 2)");
    }
}

}  // namespace
}  // namespace fcgrasp
