#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "io/ply.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// A box [0,a] x [0,b] x [0,c]. Vertex i has x = bit 0, y = bit 1, z = bit 2. Each side is a quad
// wound counter-clockwise seen from outside (checked by hand: e.g. the z = 0 side (0, 2, 3, 1)
// has (v2 - v0) x (v3 - v0) = (0,1,0) x (1,1,0) = (0,0,-1), pointing out of the box).

struct Box {
    double a = 1.0, b = 1.0, c = 1.0;
    Eigen::Vector3d vertex(int i) const {
        return {(i & 1) ? a : 0.0, (i & 2) ? b : 0.0, (i & 4) ? c : 0.0};
    }
};

const std::array<std::array<int, 4>, 6> kQuads = {{
    {0, 2, 3, 1},  // z = 0
    {4, 5, 7, 6},  // z = c
    {0, 1, 5, 4},  // y = 0
    {2, 6, 7, 3},  // y = b
    {0, 4, 6, 2},  // x = 0
    {1, 3, 7, 5},  // x = a
}};

std::vector<std::array<int, 3>> box_triangles(bool reversed) {
    std::vector<std::array<int, 3>> out;
    for (const auto& q : kQuads) {
        std::array<int, 3> t1 = {q[0], q[1], q[2]};
        std::array<int, 3> t2 = {q[0], q[2], q[3]};
        if (reversed) std::swap(t1[1], t1[2]), std::swap(t2[1], t2[2]);
        out.push_back(t1);
        out.push_back(t2);
    }
    return out;
}

// Byte writers for binary formats.
void put_bytes(std::string& out, const void* data, std::size_t n, bool big_endian) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    // The test host is little endian (x86-64 / arm64); reversing gives big endian.
    for (std::size_t i = 0; i < n; ++i) {
        out.push_back(static_cast<char>(bytes[big_endian ? n - 1 - i : i]));
    }
}
template <typename T>
void put(std::string& out, T value, bool big_endian = false) {
    put_bytes(out, &value, sizeof(T), big_endian);
}

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ = fs::temp_directory_path() / ("fcgrasp_test_mesh_" + std::to_string(::getpid()) +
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

std::string number(double v) {
    std::ostringstream out;
    out.precision(17);
    out << v;
    return out.str();
}

std::string ascii_ply(const Box& box, bool reversed) {
    std::ostringstream out;
    out << "ply\nformat ascii 1.0\ncomment unit box\n"
        << "element vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
        << "property uchar red\nproperty list uchar int extra\n"
        << "element face 6\nproperty list uchar int vertex_indices\nproperty int flags\n"
        << "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
        << "end_header\n";
    for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d v = box.vertex(i);
        out << number(v.x()) << " " << number(v.y()) << " " << number(v.z()) << " 200 2 7 8\n";
    }
    for (const auto& q : kQuads) {
        if (reversed) {
            out << "4 " << q[0] << " " << q[3] << " " << q[2] << " " << q[1] << " 0\n";
        } else {
            out << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << " 0\n";
        }
    }
    out << "0 1\n";
    return out.str();
}

std::string binary_ply(const Box& box, bool big_endian) {
    std::string out = std::string("ply\nformat ") +
                      (big_endian ? "binary_big_endian" : "binary_little_endian") +
                      " 1.0\n"
                      "element vertex 8\nproperty double x\nproperty float nx\n"
                      "property double y\nproperty double z\nproperty uchar alpha\n"
                      "element face 6\nproperty uchar flags\n"
                      "property list int uint vertex_index\n"
                      "element material 2\nproperty list ushort short ids\n"
                      "end_header\n";
    for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d v = box.vertex(i);
        put(out, v.x(), big_endian);
        put(out, 0.5f, big_endian);
        put(out, v.y(), big_endian);
        put(out, v.z(), big_endian);
        put<std::uint8_t>(out, 255);
    }
    for (const auto& q : kQuads) {
        put<std::uint8_t>(out, 1);
        put<std::int32_t>(out, 4, big_endian);
        for (int k : q) put<std::uint32_t>(out, static_cast<std::uint32_t>(k), big_endian);
    }
    for (int m = 0; m < 2; ++m) {
        put<std::uint16_t>(out, 3, big_endian);
        for (int k = 0; k < 3; ++k)
            put<std::int16_t>(out, static_cast<std::int16_t>(k), big_endian);
    }
    return out;
}

std::string obj_text(const Box& box) {
    std::ostringstream out;
    out << "# unit box\no box\n";
    for (int i = 0; i < 8; ++i) {
        const Eigen::Vector3d v = box.vertex(i);
        out << "v " << number(v.x()) << " " << number(v.y()) << " " << number(v.z()) << "\n";
    }
    out << "vt 0 0\nvn 0 0 1\ns off\n";
    const auto tris = box_triangles(false);
    for (std::size_t t = 0; t < tris.size(); ++t) {
        out << "f";
        for (int k : tris[t]) {
            // Cycle through the index forms; negative indices count back from the last vertex.
            switch (t % 4) {
                case 0:
                    out << " " << k + 1;
                    break;
                case 1:
                    out << " " << k + 1 << "/1";
                    break;
                case 2:
                    out << " " << k + 1 << "//1";
                    break;
                case 3:
                    out << " " << k - 8 << "/1/1";
                    break;
            }
        }
        out << "\n";
    }
    return out.str();
}

std::string ascii_stl(const Box& box) {
    std::ostringstream out;
    out << "solid box\n";
    for (const auto& t : box_triangles(false)) {
        out << "  facet normal 0 0 0\n    outer loop\n";
        for (int k : t) {
            const Eigen::Vector3d v = box.vertex(k);
            out << "      vertex " << number(v.x()) << " " << number(v.y()) << " " << number(v.z())
                << "\n";
        }
        out << "    endloop\n  endfacet\n";
    }
    out << "endsolid box\n";
    return out.str();
}

std::string binary_stl(const Box& box, bool solid_header) {
    std::string out(80, ' ');
    if (solid_header) out.replace(0, 9, "solid box");
    const auto tris = box_triangles(false);
    put<std::uint32_t>(out, static_cast<std::uint32_t>(tris.size()));
    for (const auto& t : tris) {
        for (int k = 0; k < 3; ++k) put<float>(out, 0.0f);
        for (int k : t) {
            const Eigen::Vector3f v = box.vertex(k).cast<float>();
            put<float>(out, v.x());
            put<float>(out, v.y());
            put<float>(out, v.z());
        }
        put<std::uint16_t>(out, 0);
    }
    return out;
}

// Faces as sets of corner positions, independent of vertex numbering and of the starting corner.
std::multiset<std::vector<double>> face_signature(const TriangleMesh& mesh) {
    std::multiset<std::vector<double>> out;
    for (const auto& f : mesh.faces) {
        std::array<Eigen::Vector3d, 3> c = {mesh.vertices[f[0]], mesh.vertices[f[1]],
                                            mesh.vertices[f[2]]};
        // Rotate so the lexicographically smallest corner comes first (keeps the winding).
        int first = 0;
        for (int k = 1; k < 3; ++k) {
            if (std::lexicographical_compare(c[k].data(), c[k].data() + 3, c[first].data(),
                                             c[first].data() + 3)) {
                first = k;
            }
        }
        std::vector<double> key;
        for (int k = 0; k < 3; ++k) {
            const Eigen::Vector3d& v = c[(first + k) % 3];
            key.insert(key.end(), {v.x(), v.y(), v.z()});
        }
        out.insert(key);
    }
    return out;
}

TriangleMesh reference_box(const Box& box, bool reversed) {
    TriangleMesh mesh;
    for (int i = 0; i < 8; ++i) mesh.vertices.push_back(box.vertex(i));
    for (const auto& t : box_triangles(reversed)) {
        mesh.faces.push_back({static_cast<std::uint32_t>(t[0]), static_cast<std::uint32_t>(t[1]),
                              static_cast<std::uint32_t>(t[2])});
    }
    return mesh;
}

std::string error_of(const std::string& path, double scale = 1.0) {
    try {
        load_mesh(path, scale);
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), path);
        return e.message();
    }
    ADD_FAILURE() << "load_mesh(" << path << ") did not throw";
    return "";
}

// ---------------------------------------------------------------------------------------------
// Loading

TEST(MeshLoad, UnitCubeInEveryFormatGivesTheSameMesh) {
    TempDir tmp;
    const Box cube;
    const auto expected = face_signature(reference_box(cube, false));
    const std::vector<std::string> files = {
        tmp.write("cube_ascii.ply", ascii_ply(cube, false)),
        tmp.write("cube_le.ply", binary_ply(cube, false)),
        tmp.write("cube_be.ply", binary_ply(cube, true)),
        tmp.write("cube.obj", obj_text(cube)),
        tmp.write("cube_ascii.stl", ascii_stl(cube)),
        tmp.write("cube_binary.stl", binary_stl(cube, false)),
        tmp.write("cube_binary_solid.STL", binary_stl(cube, true)),
    };
    for (const auto& file : files) {
        SCOPED_TRACE(file);
        const TriangleMesh mesh = load_mesh(file);
        EXPECT_EQ(mesh.vertices.size(), 8u);  // STL corners are merged
        EXPECT_EQ(mesh.faces.size(), 12u);
        EXPECT_EQ(face_signature(mesh), expected);
        EXPECT_NEAR(mesh.signed_volume(), 1.0, 1e-12);
    }
}

TEST(MeshLoad, ReversedWindingGivesNegativeVolume) {
    TempDir tmp;
    const TriangleMesh mesh = load_mesh(tmp.write("rev.ply", ascii_ply(Box{}, true)));
    EXPECT_EQ(face_signature(mesh), face_signature(reference_box(Box{}, true)));
    EXPECT_NEAR(mesh.signed_volume(), -1.0, 1e-12);
}

TEST(MeshLoad, SignedVolumeOfABoxIsItsVolume) {
    const Box box{1.0, 2.0, 3.0};
    EXPECT_NEAR(reference_box(box, false).signed_volume(), 6.0, 1e-12);
    EXPECT_NEAR(reference_box(box, true).signed_volume(), -6.0, 1e-12);
    // Translation does not change it for a closed mesh.
    TriangleMesh moved = reference_box(box, false);
    for (auto& v : moved.vertices) v += Eigen::Vector3d(5.0, -7.0, 11.0);
    EXPECT_NEAR(moved.signed_volume(), 6.0, 1e-9);
}

TEST(MeshLoad, ScaleConvertsUnits) {
    TempDir tmp;
    const Box box{1000.0, 2000.0, 500.0};  // millimetres
    const TriangleMesh mesh = load_mesh(tmp.write("mm.obj", obj_text(box)), 0.001);
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e9);
    for (const auto& v : mesh.vertices) hi = hi.cwiseMax(v);
    EXPECT_NEAR(hi.x(), 1.0, 1e-12);
    EXPECT_NEAR(hi.y(), 2.0, 1e-12);
    EXPECT_NEAR(hi.z(), 0.5, 1e-12);
    EXPECT_NEAR(mesh.signed_volume(), 1.0, 1e-12);
}

TEST(MeshLoad, CrlfLineEndingsAreAccepted) {
    TempDir tmp;
    std::string text = ascii_ply(Box{}, false);
    std::string crlf;
    for (char ch : text) {
        if (ch == '\n') crlf += '\r';
        crlf += ch;
    }
    EXPECT_EQ(load_mesh(tmp.write("crlf.ply", crlf)).faces.size(), 12u);
}

// ---------------------------------------------------------------------------------------------
// Loading errors

TEST(MeshLoadErrors, MissingFile) {
    TempDir tmp;
    const std::string path = tmp.write("x.ply", "");
    fs::remove(path);
    EXPECT_NE(error_of(path).find("not found"), std::string::npos);
}

TEST(MeshLoadErrors, UnknownExtension) {
    TempDir tmp;
    EXPECT_NE(error_of(tmp.write("cube.off", "OFF\n")).find("expected .ply, .obj or .stl"),
              std::string::npos);
}

TEST(MeshLoadErrors, BadScaleNamesTheParameter) {
    TempDir tmp;
    const std::string path = tmp.write("cube.ply", ascii_ply(Box{}, false));
    for (double scale : {0.0, -1.0, std::nan("")}) {
        try {
            load_mesh(path, scale);
            ADD_FAILURE() << "scale " << scale << " accepted";
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), "scale");
        }
    }
}

TEST(MeshLoadErrors, PlyFaceIndexPastTheVertexList) {
    TempDir tmp;
    std::string text = ascii_ply(Box{}, false);
    // Header is 16 lines, vertices on lines 17-24, faces on 25-30: face 3 is line 28.
    const std::string face3 = "4 2 6 7 3 0\n";
    text.replace(text.find(face3), face3.size(), "4 2 6 8 3 0\n");
    const std::string message = error_of(tmp.write("bad.ply", text));
    EXPECT_EQ(message, "line 28: face 3 indexes vertex 8 but there are 8 vertices (valid: 0 to 7)");
}

TEST(MeshLoadErrors, BinaryPlyFaceIndexPastTheVertexList) {
    TempDir tmp;
    std::string data = binary_ply(Box{}, false);
    // Face 5's last index is the last uint32 before the material element (2 x (2 + 3 x 2) bytes).
    const std::size_t at = data.size() - 16 - 4;
    const std::uint32_t bad = 9001;
    std::memcpy(&data[at], &bad, 4);
    EXPECT_EQ(error_of(tmp.write("bad_bin.ply", data)),
              "face 5 indexes vertex 9001 but there are 8 vertices (valid: 0 to 7)");
}

TEST(MeshLoadErrors, ObjFaceIndexPastTheVertexList) {
    TempDir tmp;
    std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
    EXPECT_EQ(error_of(tmp.write("bad.obj", text)),
              "line 5: face 2 indexes vertex 4 but there are 3 vertices (valid: 1 to 3)");
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n";
    EXPECT_NE(error_of(tmp.write("bad_neg.obj", text)).find("line 4: face 1 index -4"),
              std::string::npos);
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
    EXPECT_NE(error_of(tmp.write("zero.obj", text)).find("line 4: face 1: '0' is not a vertex"),
              std::string::npos);
}

TEST(MeshLoadErrors, TruncatedBinaryPly) {
    TempDir tmp;
    std::string data = binary_ply(Box{}, false);
    data.resize(data.size() - 16 - 10);  // cut inside face 5
    EXPECT_EQ(error_of(tmp.write("cut.ply", data)),
              "truncated binary data: the file ends inside element face 5 of 6 declared in the "
              "header");
    data.resize(data.find("end_header\n") + 11 + 30);  // inside vertex 1 (29 bytes each)
    EXPECT_NE(error_of(tmp.write("cut2.ply", data)).find("inside element vertex"),
              std::string::npos);
}

TEST(MeshLoadErrors, TruncatedOrMalformedAsciiPly) {
    TempDir tmp;
    const std::string text = ascii_ply(Box{}, false);
    const std::string cut = text.substr(0, text.find("4 0 4 6 2"));
    EXPECT_EQ(error_of(tmp.write("cut.ply", cut)),
              "truncated: the file ends before element face 4 of 6 declared in the header");

    std::string bad = text;
    bad.replace(bad.find(" 200 "), 5, " 2x0 ");
    EXPECT_NE(error_of(tmp.write("bad_value.ply", bad)).find("line 17: element vertex 0"),
              std::string::npos);

    bad = text;
    bad.replace(bad.find(" 200 "), 5, " nan ");
    EXPECT_NE(error_of(tmp.write("bad_uchar.ply", bad)).find("not a valid uchar"),
              std::string::npos);

    bad = text;
    bad.replace(bad.find("0 0 0 200"), 9, "nan 0 0 200");
    EXPECT_NE(error_of(tmp.write("nan.ply", bad)).find("line 17: vertex 0 has a non-finite"),
              std::string::npos);

    bad = text;
    bad.replace(bad.find("end_header"), 10, "end_headr");
    EXPECT_NE(error_of(tmp.write("no_end.ply", bad)).find("line 16: unexpected header line"),
              std::string::npos);

    EXPECT_NE(error_of(tmp.write("extra.ply", text + "1 2 3\n")).find("unexpected data"),
              std::string::npos);
    EXPECT_NE(error_of(tmp.write("notply.ply", "solid x\n")).find("not a PLY file"),
              std::string::npos);
}

TEST(MeshLoadErrors, NoFaces) {
    TempDir tmp;
    EXPECT_NE(error_of(tmp.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")).find("no faces"),
              std::string::npos);
}

TEST(MeshLoadErrors, StlProblems) {
    TempDir tmp;
    std::string data = binary_stl(Box{}, false);
    data.resize(data.size() - 7);
    EXPECT_NE(error_of(tmp.write("cut.stl", data)).find("says 12 triangles"), std::string::npos);

    std::string text = ascii_stl(Box{});
    text.replace(text.find("endloop"), 7, "vertex 1 1 1\n    endloop");
    EXPECT_NE(error_of(tmp.write("quad.stl", text)).find("facet 0 has 4 vertices"),
              std::string::npos);

    text = ascii_stl(Box{});
    text.resize(text.find("endfacet", text.size() / 2));
    EXPECT_NE(error_of(tmp.write("half.stl", text)).find("truncated"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Sampling

// Closed box, with a margin for rounding in the barycentric combination.
bool in_closed_box(const Eigen::Vector3d& p, const Box& box) {
    const double e = 1e-12;
    return p.x() >= -e && p.x() <= box.a + e && p.y() >= -e && p.y() <= box.b + e && p.z() >= -e &&
           p.z() <= box.c + e;
}

// Which side of the box a surface point is on: 0..5 for x=0, x=a, y=0, y=b, z=0, z=c.
int box_side(const Eigen::Vector3d& p, const Box& box) {
    const double d[6] = {std::abs(p.x()),         std::abs(p.x() - box.a), std::abs(p.y()),
                         std::abs(p.y() - box.b), std::abs(p.z()),         std::abs(p.z() - box.c)};
    return static_cast<int>(std::min_element(d, d + 6) - d);
}

void check_box_sample(const TriangleMesh& mesh, const Box& box, int n) {
    const SurfacePoints s = sample_mesh_surface(mesh, {n, 17});
    ASSERT_EQ(s.size(), static_cast<std::size_t>(n));
    ASSERT_EQ(s.normals.size(), static_cast<std::size_t>(n));
    const double sides_area[6] = {box.b * box.c, box.b * box.c, box.a * box.c,
                                  box.a * box.c, box.a * box.b, box.a * box.b};
    const double total = 2.0 * (box.a * box.b + box.b * box.c + box.a * box.c);
    int counts[6] = {0, 0, 0, 0, 0, 0};
    const Eigen::Vector3d inward[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                       Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = s.positions[static_cast<std::size_t>(i)];
        const Eigen::Vector3d& normal = s.normals[static_cast<std::size_t>(i)];
        ASSERT_TRUE(in_closed_box(p, box)) << p.transpose();
        const int side = box_side(p, box);
        const double dist[6] = {p.x(), box.a - p.x(), p.y(), box.b - p.y(), p.z(), box.c - p.z()};
        ASSERT_NEAR(dist[side], 0.0, 1e-12) << "point not on the surface: " << p.transpose();
        ASSERT_NEAR(normal.norm(), 1.0, 1e-12);
        ASSERT_NEAR((normal - inward[side]).norm(), 0.0, 1e-12) << normal.transpose();
        // Inward: a small step along the normal stays in the box, a step against it leaves.
        EXPECT_TRUE(in_closed_box(p + 0.01 * normal, box));
        EXPECT_FALSE(in_closed_box(p - 0.01 * normal, box));
        ++counts[side];
    }
    for (int side = 0; side < 6; ++side) {
        const double expected = sides_area[side] / total;
        const double sigma = std::sqrt(expected * (1.0 - expected) / n);
        EXPECT_NEAR(static_cast<double>(counts[side]) / n, expected, 4.0 * sigma)
            << "side " << side;
    }
}

TEST(MeshSample, UnitCubeSurfaceInwardNormalsAndAreaShares) {
    check_box_sample(reference_box(Box{}, false), Box{}, 12000);
}

TEST(MeshSample, ReversedWindingGivesTheSameInwardNormals) {
    check_box_sample(reference_box(Box{}, true), Box{}, 12000);
}

TEST(MeshSample, UnequalSidesAreSampledByArea) {
    // Sides of area 6, 3 and 2 (x, y, z normals): a per-face (not per-area) choice would fail.
    const Box box{1.0, 2.0, 3.0};
    check_box_sample(reference_box(box, false), box, 12000);
    check_box_sample(reference_box(box, true), box, 12000);
}

TEST(MeshSample, PerTriangleCountsOnTheCube) {
    // All 12 triangles have area 1/2, so each gets 1/12 of the points.
    const TriangleMesh mesh = reference_box(Box{}, false);
    const int n = 24000;
    const SurfacePoints s = sample_mesh_surface(mesh, {n, 3});
    int counts[12] = {};
    for (const auto& p : s.positions) {
        const int side = box_side(p, Box{});
        // Each side is split along its quad's diagonal v0-v2; which half is which is decided
        // by the in-plane coordinates.
        const Eigen::Vector3d q = p;
        double u = 0, v = 0;
        switch (side) {
            case 0:
            case 1:
                u = q.y(), v = q.z();
                break;
            case 2:
            case 3:
                u = q.x(), v = q.z();
                break;
            default:
                u = q.x(), v = q.y();
                break;
        }
        counts[2 * side + (u > v ? 1 : 0)]++;
    }
    const double p = 1.0 / 12.0;
    const double sigma = std::sqrt(p * (1 - p) / n);
    for (int count : counts) EXPECT_NEAR(static_cast<double>(count) / n, p, 4.0 * sigma);
}

TEST(MeshSample, UniformWithinATriangle) {
    // In a triangle, the corner region with barycentric weight > 1/2 for a vertex is a similar
    // triangle scaled by 1/2, so it holds 1/4 of a uniform sample. Without the sqrt, the region
    // at v0 would get 1/2.
    TriangleMesh mesh;
    mesh.vertices = {{0.2, 0.1, 0.0}, {1.3, 0.0, 0.1}, {0.4, 0.9, 0.3}};
    mesh.faces = {{0, 1, 2}};
    const int n = 20000;
    const SurfacePoints s = sample_mesh_surface(mesh, {n, 8});
    const Eigen::Vector3d a = mesh.vertices[0], b = mesh.vertices[1], c = mesh.vertices[2];
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    int corner[3] = {0, 0, 0};
    for (const auto& p : s.positions) {
        // Barycentric weights from sub-triangle areas.
        const double wa = (b - p).cross(c - p).dot(normal) / normal.squaredNorm();
        const double wb = (c - p).cross(a - p).dot(normal) / normal.squaredNorm();
        const double wc = 1.0 - wa - wb;
        ASSERT_GE(std::min({wa, wb, wc}), -1e-12);
        ASSERT_NEAR((p - a).dot(normal.normalized()), 0.0, 1e-12);
        corner[0] += wa > 0.5;
        corner[1] += wb > 0.5;
        corner[2] += wc > 0.5;
    }
    const double sigma = std::sqrt(0.25 * 0.75 / n);
    for (int count : corner) EXPECT_NEAR(static_cast<double>(count) / n, 0.25, 4.0 * sigma);
}

TEST(MeshSample, DegenerateFacesAreNeverChosen) {
    TriangleMesh mesh = reference_box(Box{}, false);
    // Zero-area faces: repeated index and collinear corners.
    mesh.vertices.push_back({0.5, 0.0, 0.0});
    mesh.faces.insert(mesh.faces.begin(), {0, 0, 1});
    mesh.faces.push_back({0, 8, 1});
    const MeshSample sample = sample_mesh(mesh, {5000, 4});
    for (const auto& n : sample.points.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-12);
    EXPECT_EQ(sample.dropped_faces, 2u);
    // The zero-area faces do not open the cube.
    EXPECT_EQ(sample.orientation.closed_components, 1u);
    EXPECT_EQ(sample.orientation.boundary_edges, 0u);
}

TEST(MeshSample, SameSeedSamePoints) {
    const TriangleMesh mesh = reference_box(Box{1, 2, 3}, false);
    const SurfacePoints a = sample_mesh_surface(mesh, {300, 5});
    const SurfacePoints b = sample_mesh_surface(mesh, {300, 5});
    const SurfacePoints c = sample_mesh_surface(mesh, {300, 6});
    int same_as_c = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a.positions[i], b.positions[i]);
        EXPECT_EQ(a.normals[i], b.normals[i]);
        same_as_c += a.positions[i] == c.positions[i];
    }
    EXPECT_EQ(same_as_c, 0);
}

TEST(MeshSample, ZeroTotalAreaGivesNoPointsAndCountsTheFaces) {
    TriangleMesh mesh;
    mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    mesh.faces = {{0, 1, 2}, {1, 1, 2}};
    const MeshSample sample = sample_mesh(mesh, {10, 1});
    EXPECT_EQ(sample.points.size(), 0u);
    EXPECT_EQ(sample.points.normals.size(), 0u);
    EXPECT_EQ(sample.dropped_faces, 2u);
    EXPECT_EQ(sample.orientation.degenerate_faces, 2u);
    EXPECT_EQ(sample_mesh_surface(mesh, {10, 1}).size(), 0u);
    // No faces at all is degenerate in the same way.
    EXPECT_EQ(sample_mesh(TriangleMesh{}, {10, 1}).points.size(), 0u);
}

TEST(MeshSample, BadCountAndBadIndices) {
    const TriangleMesh cube = reference_box(Box{}, false);
    try {
        sample_mesh_surface(cube, {0, 1});
        ADD_FAILURE() << "count 0 accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "count");
    }
    TriangleMesh bad = cube;
    bad.faces[3][1] = 99;
    EXPECT_THROW(sample_mesh_surface(bad, {10, 1}), InputError);
}

// ---------------------------------------------------------------------------------------------
// Orientation: closed parts by signed volume, open parts by ray casting

// Reverses each face's winding with probability 1/2 (seeded).
TriangleMesh flip_randomly(TriangleMesh mesh, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    for (auto& f : mesh.faces) {
        if (rng() & 1u) std::swap(f[1], f[2]);
    }
    return mesh;
}

std::size_t differing_windings(const TriangleMesh& a, const TriangleMesh& b) {
    std::size_t n = 0;
    for (std::size_t f = 0; f < a.faces.size(); ++f) n += a.faces[f] != b.faces[f];
    return n;
}

TEST(MeshOrient, ClosedCubeIsDecidedBySignedVolume) {
    const TriangleMesh cube = reference_box(Box{}, false);
    const OrientedMesh kept = orient_faces_outward(cube);
    EXPECT_EQ(kept.mesh.faces, cube.faces);
    EXPECT_EQ(kept.stats.components, 1u);
    EXPECT_EQ(kept.stats.closed_components, 1u);
    EXPECT_EQ(kept.stats.open_components, 0u);
    EXPECT_EQ(kept.stats.boundary_edges, 0u);
    EXPECT_EQ(kept.stats.voted_faces, 0u);
    EXPECT_EQ(kept.stats.flipped_faces, 0u);

    const OrientedMesh reversed = orient_faces_outward(reference_box(Box{}, true));
    EXPECT_EQ(reversed.stats.flipped_faces, 12u);
    EXPECT_EQ(face_signature(reversed.mesh), face_signature(cube));
}

TEST(MeshOrient, ClosedBoxWithRandomlyFlippedFacesStillSamplesInward) {
    const Box box{1.0, 2.0, 3.0};
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        SCOPED_TRACE(seed);
        const TriangleMesh mixed = flip_randomly(reference_box(box, false), seed);
        ASSERT_GT(differing_windings(mixed, reference_box(box, false)), 0u);
        const OrientedMesh oriented = orient_faces_outward(mixed);
        EXPECT_EQ(oriented.stats.closed_components, 1u);
        EXPECT_EQ(face_signature(oriented.mesh), face_signature(reference_box(box, false)));
        check_box_sample(mixed, box, 6000);
    }
}

// The unit box without its top (z = 1): ten triangles, the top rim is four boundary edges.
TriangleMesh open_box() {
    TriangleMesh mesh = reference_box(Box{}, false);
    mesh.faces.erase(mesh.faces.begin() + 2, mesh.faces.begin() + 4);
    return mesh;
}

TEST(MeshOrient, OpenBoxWithRandomlyFlippedFacesGetsInwardNormals) {
    const Eigen::Vector3d inward[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                       Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                       Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
    for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
        SCOPED_TRACE(seed);
        const TriangleMesh mixed = flip_randomly(open_box(), seed);
        const int n = 4000;
        const MeshSample sample = sample_mesh(mixed, {n, seed});
        ASSERT_EQ(sample.points.size(), static_cast<std::size_t>(n));
        EXPECT_EQ(sample.orientation.components, 1u);
        EXPECT_EQ(sample.orientation.open_components, 1u);
        EXPECT_EQ(sample.orientation.boundary_edges, 4u);
        EXPECT_EQ(sample.orientation.winding_conflicts, 0u);
        EXPECT_EQ(sample.orientation.voted_faces, 10u);
        EXPECT_EQ(sample.orientation.unresolved_faces, 0u);
        int right = 0;
        for (std::size_t i = 0; i < sample.points.size(); ++i) {
            const int side = box_side(sample.points.positions[i], Box{});
            ASSERT_NE(side, 5) << "a point on the removed top";
            right += (sample.points.normals[i] - inward[side]).norm() < 1e-12;
        }
        EXPECT_GE(right, n * 99 / 100);
        std::cout << "open box, seed " << seed << ": " << right << " of " << n << " inward\n";
    }
}

// A hemisphere of radius r about the origin, z <= 0 (a bowl opening upwards): a pole fan and
// `rings` - 1 bands of `segments` quads; its inside is the concave side, towards the origin.
TriangleMesh hemisphere_bowl(double r, int rings, int segments) {
    TriangleMesh mesh;
    mesh.vertices.push_back({0.0, 0.0, -r});
    for (int i = 1; i <= rings; ++i) {
        const double polar = 0.5 * M_PI * i / rings;  // from the bottom pole to the rim
        for (int j = 0; j < segments; ++j) {
            const double azimuth = 2.0 * M_PI * j / segments;
            mesh.vertices.push_back({r * std::sin(polar) * std::cos(azimuth),
                                     r * std::sin(polar) * std::sin(azimuth),
                                     -r * std::cos(polar)});
        }
    }
    const auto at = [segments](int ring, int j) {
        return static_cast<std::uint32_t>(1 + (ring - 1) * segments + (j % segments));
    };
    for (int j = 0; j < segments; ++j) mesh.faces.push_back({0, at(1, j), at(1, j + 1)});
    for (int i = 1; i < rings; ++i) {
        for (int j = 0; j < segments; ++j) {
            mesh.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            mesh.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    }
    return mesh;
}

TEST(MeshOrient, DuplicateFacesFollowTheirFirstCopy) {
    // The open box with one face repeated as stored and one repeated reversed: their edges would
    // be used by three faces; as duplicates they leave the rim and the winding alone.
    TriangleMesh mesh = open_box();
    const std::size_t n = mesh.faces.size();
    mesh.faces.push_back(mesh.faces[0]);
    mesh.faces.push_back({mesh.faces[5][1], mesh.faces[5][0], mesh.faces[5][2]});
    const OrientedMesh oriented = orient_faces_outward(flip_randomly(mesh, 3));
    EXPECT_EQ(oriented.stats.duplicate_faces, 2u);
    EXPECT_EQ(oriented.stats.non_manifold_edges, 0u);
    EXPECT_EQ(oriented.stats.boundary_edges, 4u);
    EXPECT_EQ(oriented.stats.components, 1u);
    const std::vector<std::array<std::uint32_t, 3>> outward(mesh.faces.begin(),
                                                            mesh.faces.begin() + n);
    for (std::size_t f = 0; f < n; ++f) EXPECT_EQ(oriented.mesh.faces[f], outward[f]) << f;
    const auto signature = [](TriangleMesh m, std::size_t f) {
        m.faces = {m.faces[f]};
        return face_signature(m);
    };
    EXPECT_EQ(signature(oriented.mesh, n), signature(oriented.mesh, 0));
    EXPECT_EQ(signature(oriented.mesh, n + 1), signature(oriented.mesh, 5));
}

TEST(MeshOrient, HemisphereBowlNormalsPointToTheConcaveSide) {
    const double r = 0.05;
    const TriangleMesh bowl = hemisphere_bowl(r, 12, 32);
    for (std::uint64_t seed : {5u, 6u}) {
        SCOPED_TRACE(seed);
        const int n = 3000;
        const MeshSample sample = sample_mesh(flip_randomly(bowl, seed), {n, seed});
        EXPECT_EQ(sample.orientation.open_components, 1u);
        EXPECT_EQ(sample.orientation.boundary_edges, 32u);
        int right = 0;
        for (std::size_t i = 0; i < sample.points.size(); ++i) {
            const Eigen::Vector3d& p = sample.points.positions[i];
            ASSERT_LE(p.z(), 1e-12);
            ASSERT_NEAR(p.norm(), r, 0.01 * r);
            // Flat facets of a 12 x 32 tessellation tilt less than 10 degrees from the radius.
            right += sample.points.normals[i].dot(-p.normalized()) > std::cos(10.0 * M_PI / 180.0);
        }
        EXPECT_GE(right, n * 99 / 100);
        std::cout << "bowl, seed " << seed << ": " << right << " of " << n << " inward\n";
    }
}

TEST(MeshOrient, TwoPartsAreDecidedEachOnItsOwn) {
    // A closed reversed cube and, beside it, an open box with flipped faces.
    TriangleMesh both = reference_box(Box{}, true);
    const TriangleMesh box = flip_randomly(open_box(), 9);
    for (const auto& v : box.vertices) both.vertices.push_back(v + Eigen::Vector3d(3.0, 0.0, 0.0));
    for (const auto& f : box.faces) both.faces.push_back({f[0] + 8, f[1] + 8, f[2] + 8});
    const OrientedMesh oriented = orient_faces_outward(both);
    EXPECT_EQ(oriented.stats.components, 2u);
    EXPECT_EQ(oriented.stats.closed_components, 1u);
    EXPECT_EQ(oriented.stats.open_components, 1u);
    TriangleMesh expected = reference_box(Box{}, false);
    for (const auto& f : open_box().faces) expected.faces.push_back({f[0] + 8, f[1] + 8, f[2] + 8});
    expected.vertices = both.vertices;
    EXPECT_EQ(oriented.mesh.faces, expected.faces);
}

TEST(MeshOrient, MobiusStripIsVotedPerFaceWithoutThrowing) {
    // A non-orientable strip: the winding cannot agree all the way round.
    TriangleMesh strip;
    const int segments = 48;
    for (int j = 0; j < segments; ++j) {
        const double a = 2.0 * M_PI * j / segments;
        for (const double w : {-0.2, 0.2}) {
            const double radial = 1.0 + w * std::cos(0.5 * a);
            strip.vertices.push_back(
                {radial * std::cos(a), radial * std::sin(a), w * std::sin(0.5 * a)});
        }
    }
    for (int j = 0; j < segments; ++j) {
        const auto i0 = static_cast<std::uint32_t>(2 * j);
        const bool last = j + 1 == segments;
        // The last band joins the first with its sides exchanged (the half twist).
        const std::uint32_t n0 = last ? 1u : i0 + 2, n1 = last ? 0u : i0 + 3;
        strip.faces.push_back({i0, n0, n1});
        strip.faces.push_back({i0, n1, i0 + 1});
    }
    const OrientedMesh oriented = orient_faces_outward(strip);
    EXPECT_EQ(oriented.stats.components, 1u);
    EXPECT_GE(oriented.stats.winding_conflicts, 1u);
    EXPECT_EQ(oriented.stats.voted_faces, strip.faces.size());
    for (std::size_t f = 0; f < strip.faces.size(); ++f) {
        auto before = strip.faces[f], after = oriented.mesh.faces[f];
        std::sort(before.begin(), before.end());
        std::sort(after.begin(), after.end());
        EXPECT_EQ(before, after) << "face " << f << " changed its corners";
    }
    EXPECT_EQ(oriented.stats.unresolved_faces, 0u);
}

TEST(MeshOrient, BadParamsNameTheParameter) {
    MeshOrientParams params;
    params.rays_per_side = 0;
    try {
        orient_faces_outward(open_box(), params);
        ADD_FAILURE() << "rays_per_side 0 accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "rays_per_side");
        EXPECT_EQ(e.message(), "= 0 must be >= 1");
    }
    params = MeshOrientParams{};
    params.max_voting_faces = -3;
    try {
        orient_faces_outward(open_box(), params);
        ADD_FAILURE() << "max_voting_faces -3 accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "max_voting_faces");
    }
    TriangleMesh bad = open_box();
    bad.faces[0][2] = 8;
    EXPECT_THROW(orient_faces_outward(bad), InputError);
}

// ---------------------------------------------------------------------------------------------
// PLY headers: faces or not

TEST(PlyFaceCount, CountsDeclaredFacesFromTheHeaderOnly) {
    TempDir tmp;
    EXPECT_EQ(ply_face_count(tmp.write("a.ply", ascii_ply(Box{}, false))), 6u);
    EXPECT_EQ(ply_face_count(tmp.write("b.ply", binary_ply(Box{}, true))), 6u);
    const std::string points =
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n0 0 0\n1 1 1\n";
    EXPECT_EQ(ply_face_count(tmp.write("points.ply", points)), 0u);
    std::string empty_faces = points;
    empty_faces.replace(empty_faces.find("end_header"), 10,
                        "element face 0\nproperty list uchar int vertex_indices\nend_header");
    EXPECT_EQ(ply_face_count(tmp.write("zero.ply", empty_faces)), 0u);
    // A body that is not a valid mesh does not matter: only the header is read.
    EXPECT_EQ(ply_face_count(tmp.write("cut.ply", ascii_ply(Box{}, false).substr(0, 400))), 6u);
}

TEST(PlyFaceCount, Errors) {
    TempDir tmp;
    const std::string missing = tmp.write("gone.ply", "");
    fs::remove(missing);
    EXPECT_THROW(ply_face_count(missing), InputError);
    try {
        ply_face_count(tmp.write("x.ply", "solid x\n"));
        ADD_FAILURE() << "not a PLY accepted";
    } catch (const InputError& e) {
        EXPECT_NE(e.message().find("not a PLY file"), std::string::npos);
    }
    try {
        ply_face_count(tmp.write("noend.ply", "ply\nformat ascii 1.0\nelement face 3\n"));
        ADD_FAILURE() << "header without end_header accepted";
    } catch (const InputError& e) {
        EXPECT_NE(e.message().find("no end_header"), std::string::npos);
    }
    try {
        ply_face_count(tmp.write("badcount.ply",
                                 "ply\nformat ascii 1.0\nelement face x\n"
                                 "end_header\n"));
        ADD_FAILURE() << "bad face count accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.message(),
                  "line 3: expected 'element face <count >= 0>', found 'element face x'");
    }
}

// ---------------------------------------------------------------------------------------------
// The LineMOD duck (samples/duck.ply, millimetres)

const std::string kDuck = std::string(FCGRASP_SOURCE_DIR) + "/samples/duck.ply";

// Ray-parity point-in-mesh test with a ray along +z; a per-triangle bounding box in x, y rejects
// most triangles quickly. The query points are random, so a ray through an edge or vertex has
// probability zero.
class InsideTest {
  public:
    explicit InsideTest(const TriangleMesh& mesh) {
        for (const auto& f : mesh.faces) {
            Tri t{mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]], {}, {}};
            t.lo = t.a.cwiseMin(t.b).cwiseMin(t.c);
            t.hi = t.a.cwiseMax(t.b).cwiseMax(t.c);
            tris_.push_back(t);
        }
    }
    bool inside(const Eigen::Vector3d& q) const {
        int hits = 0;
        for (const Tri& t : tris_) {
            if (q.x() < t.lo.x() || q.x() > t.hi.x() || q.y() < t.lo.y() || q.y() > t.hi.y()) {
                continue;
            }
            // Barycentric coordinates of (q.x, q.y) in the triangle's xy projection.
            const double d = (t.b.x() - t.a.x()) * (t.c.y() - t.a.y()) -
                             (t.c.x() - t.a.x()) * (t.b.y() - t.a.y());
            if (d == 0.0) continue;  // vertical triangle: the ray cannot cross it
            const double u = ((q.x() - t.a.x()) * (t.c.y() - t.a.y()) -
                              (t.c.x() - t.a.x()) * (q.y() - t.a.y())) /
                             d;
            const double v = ((t.b.x() - t.a.x()) * (q.y() - t.a.y()) -
                              (q.x() - t.a.x()) * (t.b.y() - t.a.y())) /
                             d;
            if (u < 0.0 || v < 0.0 || u + v > 1.0) continue;
            const double z = t.a.z() + u * (t.b.z() - t.a.z()) + v * (t.c.z() - t.a.z());
            if (z > q.z()) ++hits;
        }
        return hits % 2 == 1;
    }

  private:
    struct Tri {
        Eigen::Vector3d a, b, c, lo, hi;
    };
    std::vector<Tri> tris_;
};

TEST(MeshDuck, LoadsWithExpectedSizeVolumeAndBounds) {
    const auto start = std::chrono::steady_clock::now();
    const TriangleMesh duck = load_mesh(kDuck, 0.001);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    RecordProperty("load_ms", std::to_string(ms));
    std::cout << "duck.ply load: " << ms << " ms\n";
    EXPECT_EQ(duck.vertices.size(), 7912u);
    EXPECT_EQ(duck.faces.size(), 15820u);
    EXPECT_NEAR(duck.signed_volume(), 244216e-9, 0.005 * 244216e-9);
    Eigen::Vector3d lo = duck.vertices[0], hi = duck.vertices[0];
    for (const auto& v : duck.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    const Eigen::Vector3d half(0.0522146, 0.0387038, 0.0428485);
    EXPECT_LT((hi - half).cwiseAbs().maxCoeff(), 1e-6) << hi.transpose();
    EXPECT_LT((lo + half).cwiseAbs().maxCoeff(), 1e-6) << lo.transpose();
}

TEST(MeshDuck, SampledNormalsPointInside) {
    const TriangleMesh duck = load_mesh(kDuck, 0.001);
    const int n = 2000;
    const SurfacePoints s = sample_mesh_surface(duck, {n, 2004});
    const InsideTest test(duck);
    // The inside test itself: the centroid region is inside, a far point is not.
    EXPECT_TRUE(test.inside({0.0, 0.0, 0.0}));
    EXPECT_FALSE(test.inside({0.2, 0.0, 0.0}));
    int inside = 0;
    int outside_behind = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        ASSERT_NEAR(s.normals[i].norm(), 1.0, 1e-12);
        inside += test.inside(s.positions[i] + 0.002 * s.normals[i]);
        outside_behind += !test.inside(s.positions[i] - 0.002 * s.normals[i]);
    }
    // Thin parts (tail, beak) could be under 4 mm across, so allow a few steps to cross them.
    EXPECT_GE(inside, n * 99 / 100);
    EXPECT_GE(outside_behind, n * 99 / 100);
}

// Fraction of sampled points whose normal points inside the closed reference: a step of `step`
// along the normal is inside it and a step against it is not.
double fraction_inward(const SurfacePoints& s, const InsideTest& reference, double step) {
    std::size_t right = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        right += reference.inside(s.positions[i] + step * s.normals[i]) &&
                 !reference.inside(s.positions[i] - step * s.normals[i]);
    }
    return static_cast<double>(right) / static_cast<double>(s.size());
}

TEST(MeshDuck, ReversedWindingStillSamplesInward) {
    TriangleMesh duck = load_mesh(kDuck, 0.001);
    const InsideTest test(duck);
    for (auto& f : duck.faces) std::swap(f[1], f[2]);
    const MeshSample sample = sample_mesh(duck, {2000, 7});
    EXPECT_EQ(sample.orientation.closed_components, 1u);
    EXPECT_EQ(sample.orientation.flipped_faces, duck.faces.size());
    EXPECT_GE(fraction_inward(sample.points, test, 0.002), 0.98);
}

TEST(MeshDuck, OpenDuckWithRandomWindingsIsOrientedByRayCasting) {
    // Cut off the top of the duck (faces with a centroid above z = 20 mm) and shuffle windings;
    // the closed duck is the reference for inside.
    const TriangleMesh duck = load_mesh(kDuck, 0.001);
    const InsideTest test(duck);
    TriangleMesh open = duck;
    open.faces.clear();
    for (const auto& f : duck.faces) {
        const double z =
            (duck.vertices[f[0]].z() + duck.vertices[f[1]].z() + duck.vertices[f[2]].z()) / 3.0;
        if (z < 0.02) open.faces.push_back(f);
    }
    ASSERT_LT(open.faces.size(), duck.faces.size() * 9 / 10);
    const MeshSample sample = sample_mesh(flip_randomly(open, 11), {2000, 3});
    EXPECT_GE(sample.orientation.open_components, 1u);
    EXPECT_GT(sample.orientation.boundary_edges, 0u);
    EXPECT_EQ(sample.orientation.winding_conflicts, 0u);
    const double inward = fraction_inward(sample.points, test, 0.002);
    std::cout << "open duck: " << sample.orientation.components << " components, "
              << sample.orientation.boundary_edges << " boundary edges, "
              << sample.orientation.voted_faces << " voting faces ("
              << sample.orientation.undecided_faces << " tied), inward fraction " << inward << "\n";
    EXPECT_GE(inward, 0.98);
}

const std::string kBanana = std::string(FCGRASP_SOURCE_DIR) + "/tests/data/ycb_banana.obj";

TEST(MeshBanana, ClosedAndOpenSamplesPointInside) {
    const TriangleMesh banana = load_mesh(kBanana);
    const InsideTest test(banana);
    const MeshSample closed = sample_mesh(flip_randomly(banana, 4), {2000, 1});
    EXPECT_EQ(closed.orientation.components, 1u);
    EXPECT_EQ(closed.orientation.closed_components, 1u);
    EXPECT_EQ(closed.orientation.boundary_edges, 0u);
    // The banana is about 3 cm thick: 1 mm steps stay within it.
    EXPECT_GE(fraction_inward(closed.points, test, 0.001), 0.99);

    // Open it: drop the faces of one end (x > 90 mm).
    TriangleMesh open = banana;
    open.faces.clear();
    for (const auto& f : banana.faces) {
        if (banana.vertices[f[0]].x() < 0.09) open.faces.push_back(f);
    }
    ASSERT_LT(open.faces.size(), banana.faces.size());
    const MeshSample opened = sample_mesh(flip_randomly(open, 5), {2000, 2});
    EXPECT_GE(opened.orientation.open_components, 1u);
    const double inward = fraction_inward(opened.points, test, 0.001);
    std::cout << "open banana: inward fraction " << inward << "\n";
    EXPECT_GE(inward, 0.98);
}

}  // namespace
}  // namespace fcgrasp
