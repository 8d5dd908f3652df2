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
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "filters/mesh.hpp"
#include "grasp/error.hpp"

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
    const SurfacePoints s = sample_mesh_surface(mesh, {5000, 4});
    for (const auto& n : s.normals) ASSERT_NEAR(n.norm(), 1.0, 1e-12);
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

TEST(MeshSample, ZeroTotalAreaIsAnError) {
    TriangleMesh mesh;
    mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    mesh.faces = {{0, 1, 2}, {1, 1, 2}};
    try {
        sample_mesh_surface(mesh, {10, 1});
        ADD_FAILURE() << "zero-area mesh accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "mesh");
        EXPECT_NE(e.message().find("area is zero"), std::string::npos) << e.message();
    }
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

}  // namespace
}  // namespace fcgrasp
