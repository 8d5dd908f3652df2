#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "grasp/error.hpp"
#include "io/pcd.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

class TempDir {
  public:
    TempDir() {
        static int counter = 0;
        dir_ = fs::temp_directory_path() /
               ("fcgrasp_test_pcd_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string write(const std::string& name, const std::string& content) const {
        std::ofstream(path(name), std::ios::binary) << content;
        return path(name);
    }
    std::size_t file_count() const {
        return static_cast<std::size_t>(
            std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
    }

  private:
    fs::path dir_;
};

// Through volatile: GCC 12.2 at -O2 (SLP vectorizer) was seen to drop a paired
// double -> float -> double round trip such as v.cast<float>().cast<double>().
Eigen::Vector3d float_rounded(const Eigen::Vector3d& v) {
    volatile float x = static_cast<float>(v.x());
    volatile float y = static_cast<float>(v.y());
    volatile float z = static_cast<float>(v.z());
    return {x, y, z};
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

SurfacePoints random_points(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    SurfacePoints points;
    for (int i = 0; i < n; ++i) {
        points.positions.emplace_back(uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2),
                                      uniform(rng, -0.2, 0.2));
        Eigen::Vector3d normal(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
        points.normals.push_back(normal.normalized());
    }
    return points;
}

pcl::PointCloud<pcl::PointNormal> to_cloud(const SurfacePoints& points) {
    pcl::PointCloud<pcl::PointNormal> cloud;
    for (std::size_t i = 0; i < points.size(); ++i) {
        pcl::PointNormal p;
        p.x = static_cast<float>(points.positions[i].x());
        p.y = static_cast<float>(points.positions[i].y());
        p.z = static_cast<float>(points.positions[i].z());
        p.normal_x = static_cast<float>(points.normals[i].x());
        p.normal_y = static_cast<float>(points.normals[i].y());
        p.normal_z = static_cast<float>(points.normals[i].z());
        p.curvature = 0.0f;
        cloud.push_back(p);
    }
    return cloud;
}

std::string error_of(const std::string& path) {
    try {
        read_surface_points_pcd(path);
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), path);
        return e.message();
    }
    ADD_FAILURE() << "read_surface_points_pcd(" << path << ") did not throw";
    return "";
}

std::string pcd_header(const std::string& data, std::size_t points) {
    std::ostringstream out;
    out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        << "FIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\nTYPE F F F F F F\n"
        << "COUNT 1 1 1 1 1 1\nWIDTH " << points << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
        << "POINTS " << points << "\nDATA " << data << "\n";
    return out.str();
}

std::string ascii_rows(int n) {
    std::string out;
    for (int i = 0; i < n; ++i) out += std::to_string(i) + " 0 0 0 0 1\n";
    return out;
}

// ---------------------------------------------------------------------------------------------

TEST(PcdIo, BinaryRoundTripIsExactInFloat) {
    TempDir tmp;
    const SurfacePoints points = random_points(100, 12);
    const std::string path = tmp.path("cloud.pcd");
    write_surface_points_pcd(path, points);
    EXPECT_EQ(tmp.file_count(), 1u);  // the temporary was renamed, not left behind
    const SurfacePoints back = read_surface_points_pcd(path);
    ASSERT_EQ(back.size(), 100u);
    for (std::size_t i = 0; i < back.size(); ++i) {
        EXPECT_EQ(back.positions[i], float_rounded(points.positions[i]));
        const Eigen::Vector3d n = float_rounded(points.normals[i]);
        EXPECT_LT((back.normals[i] - n.normalized()).norm(), 1e-15);
        EXPECT_LT((back.normals[i] - points.normals[i]).norm(), 1e-7);
    }
    // Overwriting an existing file works too.
    write_surface_points_pcd(path, random_points(5, 13));
    EXPECT_EQ(read_surface_points_pcd(path).size(), 5u);
    EXPECT_EQ(tmp.file_count(), 1u);
}

TEST(PcdIo, ReadsAsciiWrittenByPcl) {
    TempDir tmp;
    const SurfacePoints points = random_points(50, 3);
    const std::string path = tmp.path("ascii.pcd");
    ASSERT_EQ(pcl::io::savePCDFileASCII(path, to_cloud(points)), 0);
    const SurfacePoints back = read_surface_points_pcd(path);
    ASSERT_EQ(back.size(), 50u);
    for (std::size_t i = 0; i < back.size(); ++i) {
        EXPECT_LT((back.positions[i] - points.positions[i]).norm(), 1e-6);
        EXPECT_LT((back.normals[i] - points.normals[i]).norm(), 1e-6);
    }
}

TEST(PcdIo, ReadsBinaryCompressedWrittenByPcl) {
    TempDir tmp;
    const SurfacePoints points = random_points(60, 4);
    const std::string path = tmp.path("compressed.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(path, to_cloud(points)), 0);
    const SurfacePoints back = read_surface_points_pcd(path);
    ASSERT_EQ(back.size(), 60u);
    for (std::size_t i = 0; i < back.size(); ++i) {
        EXPECT_EQ(back.positions[i], float_rounded(points.positions[i]));
        EXPECT_LT((back.normals[i] - points.normals[i]).norm(), 1e-7);
    }
}

TEST(PcdIo, HandWrittenAsciiWithExtraFieldsAndLongNormals) {
    TempDir tmp;
    const std::string text =
        "VERSION .7\nFIELDS rgb x y z intensity normal_x normal_y normal_z\n"
        "SIZE 4 4 4 4 2 4 4 4\nTYPE U F F F U F F F\nCOUNT 1 1 1 1 1 1 1 1\n"
        "WIDTH 4\nHEIGHT 1\nPOINTS 4\nDATA ascii\n"
        "7 0 0 0 9 2 0 0\n7 1 0 0 9 0 -3 0\n7 0 1 0 9 0 0 0.5\n7 0 0 1 9 1 1 1\n";
    const SurfacePoints back = read_surface_points_pcd(tmp.write("extra.pcd", text));
    ASSERT_EQ(back.size(), 4u);
    EXPECT_EQ(back.positions[1], Eigen::Vector3d(1, 0, 0));
    EXPECT_EQ(back.normals[0], Eigen::Vector3d(1, 0, 0));
    EXPECT_EQ(back.normals[1], Eigen::Vector3d(0, -1, 0));
    EXPECT_EQ(back.normals[2], Eigen::Vector3d(0, 0, 1));
    EXPECT_NEAR(back.normals[3].norm(), 1.0, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Errors

TEST(PcdIoErrors, MissingFile) {
    TempDir tmp;
    EXPECT_NE(error_of(tmp.path("nothing.pcd")).find("file not found"), std::string::npos);
}

TEST(PcdIoErrors, MissingNormalFields) {
    TempDir tmp;
    pcl::PointCloud<pcl::PointXYZ> cloud;
    for (int i = 0; i < 5; ++i) cloud.push_back(pcl::PointXYZ(i, 0, 0));
    const std::string path = tmp.path("xyz.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_EQ(error_of(path),
              "missing field(s) normal_x normal_y normal_z; the file has fields x y z but x y z "
              "normal_x normal_y normal_z are needed");
}

TEST(PcdIoErrors, NanCoordinateNamesThePoint) {
    TempDir tmp;
    auto cloud = to_cloud(random_points(30, 5));
    cloud[17].y = std::numeric_limits<float>::quiet_NaN();
    const std::string path = tmp.path("nan.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_NE(error_of(path).find("point 17 has a non-finite coordinate"), std::string::npos);
}

TEST(PcdIoErrors, InfNormalNamesThePoint) {
    TempDir tmp;
    auto cloud = to_cloud(random_points(30, 6));
    cloud[5].normal_z = -std::numeric_limits<float>::infinity();
    const std::string path = tmp.path("inf.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_NE(error_of(path).find("point 5 has a non-finite normal"), std::string::npos);
}

TEST(PcdIoErrors, ZeroNormalNamesThePoint) {
    TempDir tmp;
    auto cloud = to_cloud(random_points(30, 7));
    cloud[8].normal_x = cloud[8].normal_y = cloud[8].normal_z = 0.0f;
    const std::string path = tmp.path("zero.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_NE(error_of(path).find("point 8 has a zero-length normal"), std::string::npos);
    // Just below the 1e-6 limit is still rejected; just above is accepted and normalized.
    cloud[8].normal_x = 9e-7f;
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_NE(error_of(path).find("point 8 has a zero-length normal"), std::string::npos);
    cloud[8].normal_x = 2e-6f;
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud), 0);
    EXPECT_EQ(read_surface_points_pcd(path).normals[8], Eigen::Vector3d(1, 0, 0));
}

TEST(PcdIoErrors, TooFewPoints) {
    TempDir tmp;
    const std::string path = tmp.path("three.pcd");
    ASSERT_EQ(pcl::io::savePCDFileBinary(path, to_cloud(random_points(3, 8))), 0);
    EXPECT_EQ(error_of(path), "has 3 points; at least 4 are needed");
}

TEST(PcdIoErrors, HugePointCountInASmallBinaryFile) {
    TempDir tmp;
    const std::string path =
        tmp.write("huge.pcd", pcd_header("binary", 10000000) + std::string(1000, '\0'));
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(error_of(path),
              "truncated: the header declares 10000000 points of 24 bytes (240000000 bytes of "
              "binary data) but only 1000 bytes follow the header");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);
}

TEST(PcdIoErrors, HugePointCountInASmallCompressedFile) {
    TempDir tmp;
    std::string body;
    const std::uint32_t sizes[2] = {100, 240000000};
    body.append(reinterpret_cast<const char*>(sizes), 8);
    body.append(100, '\0');
    const std::string path =
        tmp.write("huge_lzf.pcd", pcd_header("binary_compressed", 10000000) + body);
    EXPECT_NE(error_of(path).find("100 bytes of compressed data cannot hold"), std::string::npos);
}

TEST(PcdIoErrors, CorruptCompressedData) {
    TempDir tmp;
    // Sizes say 16 compressed bytes unpack to 4 x 24; the bytes are not a valid LZF stream.
    std::string body("\x10\0\0\0\x60\0\0\0", 8);
    body.append(16, '\xff');
    EXPECT_EQ(error_of(tmp.write("bad_lzf.pcd", pcd_header("binary_compressed", 4) + body)),
              "PCL could not read the binary_compressed data (corrupt or inconsistent with the "
              "header)");
}

TEST(PcdIoErrors, TruncatedAsciiData) {
    TempDir tmp;
    const std::string path = tmp.write("short.pcd", pcd_header("ascii", 10) + ascii_rows(6));
    EXPECT_EQ(error_of(path), "truncated: the ascii data has 6 points but the header declares 10");
    // A row cut short is reported with its line.
    std::string rows = ascii_rows(10);
    rows.resize(rows.size() - 4);
    EXPECT_EQ(error_of(tmp.write("cut.pcd", pcd_header("ascii", 10) + rows)),
              "line 21: point 9 has 4 values; each point has 6");
    rows = ascii_rows(10);
    rows.replace(rows.find("3 0 0 0 0 1"), 11, "3 0 0 0 0 x1");
    EXPECT_EQ(error_of(tmp.write("word.pcd", pcd_header("ascii", 10) + rows)),
              "line 15: point 3: 'x1' is not a number");
}

TEST(PcdIoErrors, TruncatedBinaryData) {
    TempDir tmp;
    const std::string path = tmp.path("cut.pcd");
    write_surface_points_pcd(path, random_points(10, 9));
    fs::resize_file(path, fs::file_size(path) - 5);
    EXPECT_NE(error_of(path).find("truncated"), std::string::npos);
}

TEST(PcdIoErrors, MalformedHeaders) {
    TempDir tmp;
    EXPECT_NE(
        error_of(tmp.write("nodata.pcd", "VERSION .7\nFIELDS x y z\n")).find("without a DATA"),
        std::string::npos);
    std::string text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("TYPE F F F F F F"), 16, "TYPE F F F F F");
    EXPECT_NE(error_of(tmp.write("type.pcd", text)).find("TYPE has 5 entries but FIELDS has 6"),
              std::string::npos);
    text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("SIZE 4 4 4 4 4 4"), 16, "SIZE 8 4 4 4 4 4");
    EXPECT_NE(error_of(tmp.write("double.pcd", text)).find("field x is TYPE F SIZE 8"),
              std::string::npos);
    text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("WIDTH 4"), 7, "WIDTH 5");
    EXPECT_NE(error_of(tmp.write("width.pcd", text)).find("differs from POINTS 4"),
              std::string::npos);
    EXPECT_NE(error_of(tmp.write("garbage.pcd", std::string(5000, 'x'))).find("DATA"),
              std::string::npos);
}

// PCL's header reader goes on past DATA while lines start with a header keyword (a prefix test
// on the first word), so binary data that begins like one would be read as header: fuzz_pcd found
// data starting "COLUMNS" and binary bytes, which made PCL allocate exabytes.
TEST(PcdIoErrors, HeaderKeywordRightAfterDataIsRefused) {
    TempDir tmp;
    const std::string path = tmp.path("cloud.pcd");
    write_surface_points_pcd(path, random_points(4, 10));
    std::ifstream in(path, std::ios::binary);
    const std::string bytes(std::istreambuf_iterator<char>(in), {});
    const std::size_t data = bytes.find("DATA binary\n") + 12;
    ASSERT_GT(bytes.size(), data + 12);
    const auto with_data_start = [&](const std::string& name, const std::string& start) {
        std::string patched = bytes;
        patched.replace(data, start.size(), start);
        return tmp.write(name, patched);
    };
    EXPECT_EQ(error_of(with_data_start("columns.pcd", std::string("COLUMNS\0\0\xfe\n", 11))),
              "header line 12: 'COLUMNS\\x00\\x00\\xfe' follows the DATA line but starts with "
              "COLUMNS, which PCL would read as one more header entry; the data must not start "
              "with a header keyword (a corrupt file?)");
    // PCL skips an empty line and a comment and reads on; its keyword test is on a prefix.
    EXPECT_NE(error_of(with_data_start("width.pcd", "\n#\nWIDTHS 3\n"))
                  .find("header line 14: 'WIDTHS 3' follows the DATA line but starts with WIDTH"),
              std::string::npos);
    // Data that PCL stops at reads as it did: 0.01f starts with '\n' (an empty line), and '#'
    // (a comment) followed by a line of floats.
    const auto cloud = [&](float x0) {
        pcl::PointCloud<pcl::PointNormal> c = to_cloud(random_points(4, 10));
        c[0].x = x0;
        return c;
    };
    float hash_first = 0.0f;
    const std::uint32_t hash_bits = 0x3c23d723;  // little endian: '#', 0xd7, '#', '<'
    std::memcpy(&hash_first, &hash_bits, 4);
    for (const float x0 : {0.01f, hash_first}) {
        ASSERT_EQ(pcl::io::savePCDFileBinary(path, cloud(x0)), 0);
        EXPECT_EQ(read_surface_points_pcd(path).positions[0].x(), x0);
    }
}

TEST(PcdIoErrors, HeaderBytesAndLineLength) {
    TempDir tmp;
    std::string text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("normal_x "), 9, std::string("normal_x\0 ", 10));
    EXPECT_EQ(error_of(tmp.write("nul.pcd", text)),
              "header line 3: 'FIELDS x y z normal_x\\x00 normal_y normal_z' has the byte \\x00 at "
              "column 22, which is not printable ASCII; a PCD header is text up to and including "
              "its DATA line");
    text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("HEIGHT 1"), 8, "HEIGHT\v1");
    EXPECT_NE(
        error_of(tmp.write("vt.pcd", text)).find("header line 8: 'HEIGHT\\x0b1' has the byte"),
        std::string::npos);
    // UTF-8 is text in a comment (PCL skips comments), not in an entry.
    text = "# scann\xc3\xa9 \xe2\x80\x94 tab\there\r\n" + pcd_header("ascii", 4) + ascii_rows(4);
    EXPECT_EQ(read_surface_points_pcd(tmp.write("utf8.pcd", text)).size(), 4u);
    text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("FIELDS x"), 8, "FIELDS \xc3\xa9");
    EXPECT_NE(error_of(tmp.write("utf8_field.pcd", text)).find("header line 3: "),
              std::string::npos);
    // A line is held only up to 64 KiB, so a long one is refused without reading it whole.
    text = "#" + std::string(70000, 'x') + "\n" + pcd_header("ascii", 4) + ascii_rows(4);
    EXPECT_EQ(error_of(tmp.write("long.pcd", text)),
              "header line 1: longer than 65536 bytes; PCD header lines are short text (is this a "
              "PCD file?)");
    text = "#" + std::string(65535, 'x') + "\n" + pcd_header("ascii", 4) + ascii_rows(4);
    EXPECT_EQ(read_surface_points_pcd(tmp.write("just_short.pcd", text)).size(), 4u);
    for (const char* version : {"VERSION\n", "VERSION abc\n", "VERSION 0.7 0.6\n"}) {
        text = pcd_header("ascii", 4) + ascii_rows(4);
        text.replace(text.find("VERSION 0.7\n"), 12, version);
        EXPECT_NE(error_of(tmp.write("version.pcd", text))
                      .find("header line 2: VERSION must be one number such as 0.7"),
                  std::string::npos)
            << version;
    }
    text = pcd_header("ascii", 4) + ascii_rows(4);
    text.replace(text.find("VERSION 0.7\n"), 12, "VERSION .7\n");
    EXPECT_EQ(read_surface_points_pcd(tmp.write("version.pcd", text)).size(), 4u);
}

TEST(PcdIo, WrittenBytesAreThoseOfPcl) {
    // The writer builds PCL's binary layout in memory; PCL itself is the oracle.
    TempDir tmp;
    const SurfacePoints points = random_points(57, 5);
    write_surface_points_pcd(tmp.path("ours.pcd"), points);
    ASSERT_EQ(pcl::io::savePCDFileBinary(tmp.path("pcl.pcd"), to_cloud(points)), 0);
    auto bytes = [&](const std::string& name) {
        std::ifstream in(tmp.path(name), std::ios::binary);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    EXPECT_GT(bytes("ours.pcd").size(), 57u * 7 * 4);
    EXPECT_EQ(bytes("ours.pcd"), bytes("pcl.pcd"));
}

TEST(PcdIoErrors, WriteFailuresNameThePath) {
    TempDir tmp;
    const std::string path = tmp.path("no_such_dir/out.pcd");
    try {
        write_surface_points_pcd(path, random_points(5, 1));
        ADD_FAILURE() << "write into a missing directory succeeded";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), path);
    }
    SurfacePoints mismatched = random_points(5, 1);
    mismatched.normals.pop_back();
    EXPECT_THROW(write_surface_points_pcd(tmp.path("m.pcd"), mismatched), InputError);
}

}  // namespace
}  // namespace fcgrasp
