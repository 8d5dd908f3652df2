#include "pipeline/io/pcd.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <system_error>
#include <vector>

#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

constexpr std::array<const char*, 6> kRequiredFields = {"x",        "y",        "z",
                                                        "normal_x", "normal_y", "normal_z"};
constexpr std::size_t kMinPoints = 4;
constexpr double kMinNormalLength = 1e-6;
// Headers are a few hundred bytes; the cap stops a binary file without newlines from being read
// whole as "header".
constexpr std::size_t kMaxHeaderBytes = 1 << 20;
// An LZF back-reference expands 3 bytes to at most 264, so no valid stream grows beyond this.
constexpr std::uint64_t kMaxLzfExpansion = 89;

// PCL prints its own diagnostics for every failure; ours are more specific, so PCL is silenced
// while we call it and the caller's level is restored afterwards.
class QuietPcl {
  public:
    QuietPcl() : saved_(pcl::console::getVerbosityLevel()) {
        pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    }
    ~QuietPcl() { pcl::console::setVerbosityLevel(saved_); }
    QuietPcl(const QuietPcl&) = delete;
    QuietPcl& operator=(const QuietPcl&) = delete;

  private:
    pcl::console::VERBOSITY_LEVEL saved_;
};

std::vector<std::string> split(const std::string& line) {
    std::istringstream in(line);
    std::vector<std::string> tokens;
    for (std::string token; in >> token;) tokens.push_back(token);
    return tokens;
}

bool parse_u64(const std::string& text, std::uint64_t& value) {
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return false;
    errno = 0;
    char* end = nullptr;
    const unsigned long long parsed = std::strtoull(text.c_str(), &end, 10);
    if (errno == ERANGE || *end != '\0') return false;
    value = parsed;
    return true;
}

// Accepts what PCL's ASCII reader accepts as a value, including nan and inf (rejected later with
// the point's index).
bool is_number(std::string_view token) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    double value = 0.0;
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(token.data(), end, value);
    return (result.ec == std::errc() || result.ec == std::errc::result_out_of_range) &&
           result.ptr == end;
}

std::string join(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& name : names) out += (out.empty() ? "" : " ") + name;
    return out.empty() ? "(none)" : out;
}

std::string vector_text(float x, float y, float z) {
    std::ostringstream out;
    out << "(" << x << " " << y << " " << z << ")";
    return out.str();
}

/// What our own scan of the header finds; enough to bound the data before PCL allocates it
/// (PCL's readHeader already resizes the buffer to POINTS x point size).
struct PcdHeader {
    std::vector<std::string> fields;
    std::vector<std::uint64_t> sizes;
    std::vector<char> types;
    std::vector<std::uint64_t> counts;
    std::uint64_t points = 0;
    std::uint64_t point_step = 0;
    std::uint64_t values_per_point = 0;
    std::string data;
    std::uint64_t data_offset = 0;
    std::size_t header_lines = 0;
};

PcdHeader scan_header(const std::string& path, std::ifstream& in) {
    PcdHeader header;
    bool have_points = false;
    bool have_width = false;
    bool have_height = false;
    bool have_size = false;
    bool have_type = false;
    std::uint64_t width = 0;
    std::uint64_t height = 0;
    std::size_t line_number = 0;
    std::uint64_t consumed = 0;
    std::string line;
    while (header.data.empty()) {
        if (!std::getline(in, line)) {
            throw InputError(path, "the PCD header ends without a DATA line (after " +
                                       std::to_string(line_number) + " lines)");
        }
        ++line_number;
        consumed += line.size() + (in.eof() ? 0 : 1);
        if (consumed > kMaxHeaderBytes) {
            throw InputError(path, "no DATA line within the first 1 MiB; this is not a PCD file");
        }
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty() || tokens[0][0] == '#') continue;
        const std::string where = "header line " + std::to_string(line_number) + ": ";
        const std::string& key = tokens[0];
        const std::size_t n = tokens.size() - 1;
        const auto check_count = [&](const char* what) {
            if (header.fields.empty()) {
                throw InputError(path, where + what + " before FIELDS");
            }
            if (n != header.fields.size()) {
                throw InputError(path, where + what + " has " + std::to_string(n) +
                                           " entries but FIELDS has " +
                                           std::to_string(header.fields.size()));
            }
        };
        if (key == "VERSION") {
            continue;
        } else if (key == "FIELDS" || key == "COLUMNS") {
            header.fields.assign(tokens.begin() + 1, tokens.end());
            if (header.fields.empty()) throw InputError(path, where + "FIELDS lists no fields");
            header.sizes.assign(n, 4);
            header.types.assign(n, 'F');
            header.counts.assign(n, 1);
        } else if (key == "SIZE") {
            check_count("SIZE");
            for (std::size_t i = 0; i < n; ++i) {
                std::uint64_t size = 0;
                if (!parse_u64(tokens[i + 1], size) ||
                    (size != 1 && size != 2 && size != 4 && size != 8)) {
                    throw InputError(path, where + "SIZE " + tokens[i + 1] + " of field " +
                                               header.fields[i] + " must be 1, 2, 4 or 8");
                }
                header.sizes[i] = size;
            }
            have_size = true;
        } else if (key == "TYPE") {
            check_count("TYPE");
            for (std::size_t i = 0; i < n; ++i) {
                const std::string& type = tokens[i + 1];
                if (type != "F" && type != "I" && type != "U") {
                    throw InputError(path, where + "TYPE " + type + " of field " +
                                               header.fields[i] + " must be F, I or U");
                }
                header.types[i] = type[0];
            }
            have_type = true;
        } else if (key == "COUNT") {
            check_count("COUNT");
            for (std::size_t i = 0; i < n; ++i) {
                std::uint64_t count = 0;
                if (!parse_u64(tokens[i + 1], count) || count < 1 || count > (1u << 20)) {
                    throw InputError(path, where + "COUNT " + tokens[i + 1] + " of field " +
                                               header.fields[i] +
                                               " must be a whole number in [1, 1048576]");
                }
                header.counts[i] = count;
            }
        } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
            std::uint64_t value = 0;
            if (n != 1 || !parse_u64(tokens[1], value) || value > 0xffffffffULL) {
                throw InputError(
                    path, where + key + " must be one whole number < 2^32, found '" + line + "'");
            }
            if (key == "WIDTH") {
                width = value, have_width = true;
            } else if (key == "HEIGHT") {
                height = value, have_height = true;
            } else {
                header.points = value, have_points = true;
            }
        } else if (key == "VIEWPOINT") {
            if (n != 7) {
                throw InputError(path, where + "VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz)");
            }
        } else if (key == "DATA") {
            if (n != 1 || (tokens[1] != "ascii" && tokens[1] != "binary" &&
                           tokens[1] != "binary_compressed")) {
                throw InputError(path, where +
                                           "DATA must be ascii, binary or binary_compressed, "
                                           "found '" +
                                           line + "'");
            }
            header.data = tokens[1];
            header.data_offset = consumed;
            header.header_lines = line_number;
        } else {
            throw InputError(path, where + "unknown header entry '" + key +
                                       "'; expected VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, "
                                       "HEIGHT, VIEWPOINT, POINTS or DATA");
        }
    }
    if (header.fields.empty()) throw InputError(path, "the PCD header has no FIELDS line");
    if (!have_size || !have_type) {
        throw InputError(
            path, std::string("the PCD header has no ") + (have_size ? "TYPE" : "SIZE") + " line");
    }
    // PCL takes the count from POINTS and refuses a file without it.
    if (!have_points) throw InputError(path, "the PCD header has no POINTS line");
    const std::uint64_t rows = have_height ? height : 1;
    if (have_width && width * rows != header.points) {
        throw InputError(path, "the PCD header's WIDTH x HEIGHT (" + std::to_string(width) + " x " +
                                   std::to_string(rows) + ") differs from POINTS " +
                                   std::to_string(header.points));
    }
    for (std::size_t i = 0; i < header.fields.size(); ++i) {
        header.point_step += header.sizes[i] * header.counts[i];
        header.values_per_point += header.counts[i];
    }

    std::vector<std::string> missing;
    for (const char* name : kRequiredFields) {
        std::size_t found = header.fields.size();
        for (std::size_t i = 0; i < header.fields.size(); ++i) {
            if (header.fields[i] == name) found = i;
        }
        if (found == header.fields.size()) {
            missing.push_back(name);
        } else if (header.types[found] != 'F' || header.sizes[found] != 4 ||
                   header.counts[found] != 1) {
            throw InputError(path, std::string("field ") + name + " is TYPE " +
                                       header.types[found] + " SIZE " +
                                       std::to_string(header.sizes[found]) + " COUNT " +
                                       std::to_string(header.counts[found]) +
                                       "; x y z normal_x normal_y normal_z must be float32 "
                                       "(TYPE F SIZE 4 COUNT 1)");
        }
    }
    if (!missing.empty()) {
        throw InputError(path, "missing field(s) " + join(missing) + "; the file has fields " +
                                   join(header.fields) +
                                   " but x y z normal_x normal_y normal_z are needed");
    }
    if (header.points < kMinPoints) {
        throw InputError(path, "has " + std::to_string(header.points) + " points; at least " +
                                   std::to_string(kMinPoints) + " are needed");
    }
    return header;
}

// Bounds the data section by the file size so that a lying header cannot make PCL allocate.
void check_data_size(const std::string& path, const PcdHeader& header, std::ifstream& in,
                     std::uint64_t file_size) {
    const std::uint64_t available = file_size - std::min(file_size, header.data_offset);
    const std::string claim = "the header declares " + std::to_string(header.points) +
                              " points of " + std::to_string(header.point_step) + " bytes";
    if (header.data == "binary") {
        if (header.points > available / header.point_step) {
            throw InputError(path, "truncated: " + claim + " (" +
                                       std::to_string(header.points * header.point_step) +
                                       " bytes of binary data) but only " +
                                       std::to_string(available) + " bytes follow the header");
        }
        return;
    }
    if (header.data == "binary_compressed") {
        unsigned char sizes[8];
        if (available < 8 || !in.read(reinterpret_cast<char*>(sizes), 8)) {
            throw InputError(path,
                             "truncated: binary_compressed data needs an 8-byte size "
                             "prefix but only " +
                                 std::to_string(available) + " bytes follow the header");
        }
        const auto le32 = [&](int at) {
            return static_cast<std::uint64_t>(sizes[at]) |
                   (static_cast<std::uint64_t>(sizes[at + 1]) << 8) |
                   (static_cast<std::uint64_t>(sizes[at + 2]) << 16) |
                   (static_cast<std::uint64_t>(sizes[at + 3]) << 24);
        };
        const std::uint64_t compressed = le32(0);
        const std::uint64_t uncompressed = le32(4);
        if (compressed > available - 8) {
            throw InputError(path, "truncated: the compressed block claims " +
                                       std::to_string(compressed) + " bytes but only " +
                                       std::to_string(available - 8) + " follow");
        }
        if (uncompressed / header.point_step != header.points ||
            uncompressed % header.point_step != 0) {
            throw InputError(path, claim + " but the compressed block unpacks to " +
                                       std::to_string(uncompressed) + " bytes");
        }
        if (uncompressed > kMaxLzfExpansion * compressed + 64) {
            throw InputError(path, claim + ", which " + std::to_string(compressed) +
                                       " bytes of compressed data cannot hold");
        }
        return;
    }
    // ascii: counting the rows here (cheap, no allocation) gives exact messages.
    // PCL reads a malformed number as 0 without complaint, so every value is checked here.
    std::uint64_t rows = 0;
    std::size_t line_number = header.header_lines;
    for (std::string line; std::getline(in, line);) {
        ++line_number;
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty()) continue;
        const std::string where =
            "line " + std::to_string(line_number) + ": point " + std::to_string(rows);
        if (tokens.size() != header.values_per_point) {
            throw InputError(path, where + " has " + std::to_string(tokens.size()) +
                                       " values; each point has " +
                                       std::to_string(header.values_per_point));
        }
        for (const std::string& token : tokens) {
            if (!is_number(token)) {
                throw InputError(path, where + ": '" + token + "' is not a number");
            }
        }
        ++rows;
    }
    if (rows != header.points) {
        throw InputError(path, std::string(rows < header.points ? "truncated: " : "") +
                                   "the ascii data has " + std::to_string(rows) +
                                   " points but the header declares " +
                                   std::to_string(header.points));
    }
}

}  // namespace

SurfacePoints read_surface_points_pcd(const std::string& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) {
        throw InputError(path,
                         "file not found; expected a PCD file with x y z normal_x "
                         "normal_y normal_z");
    }
    if (!std::filesystem::is_regular_file(status)) {
        throw InputError(path, "is not a regular file; expected a PCD file");
    }
    const std::uint64_t file_size = std::filesystem::file_size(path, ec);
    std::ifstream in(path, std::ios::binary);
    if (ec || !in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    const PcdHeader header = scan_header(path, in);
    check_data_size(path, header, in, file_size);
    in.close();

    pcl::PointCloud<pcl::PointNormal> cloud;
    {
        QuietPcl quiet;
        pcl::PCDReader reader;
        pcl::PCLPointCloud2 blob;
        Eigen::Vector4f origin;
        Eigen::Quaternionf orientation;
        int version = 0;
        int data_type = 0;
        unsigned int data_idx = 0;
        int result = -1;
        try {
            result =
                reader.readHeader(path, blob, origin, orientation, version, data_type, data_idx);
            if (result == 0) result = reader.read(path, cloud);
        } catch (const std::exception& e) {
            throw InputError(path, std::string("PCL could not read the file: ") + e.what());
        }
        if (result != 0) {
            throw InputError(path, "PCL could not read the " + header.data +
                                       " data (corrupt or inconsistent with the header)");
        }
    }
    if (cloud.size() != header.points) {
        throw InputError(path, "PCL read " + std::to_string(cloud.size()) +
                                   " points but the header declares " +
                                   std::to_string(header.points));
    }

    SurfacePoints out;
    out.positions.reserve(cloud.size());
    out.normals.reserve(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const pcl::PointNormal& p = cloud[i];
        const auto which = [i]() { return "point " + std::to_string(i); };
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            throw InputError(path, which() + " has a non-finite coordinate " +
                                       vector_text(p.x, p.y, p.z) +
                                       "; every coordinate must be finite");
        }
        if (!std::isfinite(p.normal_x) || !std::isfinite(p.normal_y) ||
            !std::isfinite(p.normal_z)) {
            throw InputError(path, which() + " has a non-finite normal " +
                                       vector_text(p.normal_x, p.normal_y, p.normal_z) +
                                       "; every normal must be finite");
        }
        const Eigen::Vector3d normal(p.normal_x, p.normal_y, p.normal_z);
        const double length = normal.norm();
        if (length < kMinNormalLength) {
            throw InputError(path, which() + " has a zero-length normal " +
                                       vector_text(p.normal_x, p.normal_y, p.normal_z) +
                                       "; normals must have length >= 1e-6");
        }
        out.positions.emplace_back(p.x, p.y, p.z);
        out.normals.push_back(normal / length);
    }
    return out;
}

void write_surface_points_pcd(const std::string& path, const SurfacePoints& points) {
    if (points.positions.size() != points.normals.size()) {
        throw InputError(path, "cannot write " + std::to_string(points.positions.size()) +
                                   " positions with " + std::to_string(points.normals.size()) +
                                   " normals; the counts must match");
    }
    if (points.positions.empty()) {
        throw InputError(path, "no points to write; a PCD file needs at least one point");
    }
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
        throw InputError(path,
                         "cannot be written: directory " + parent.string() + " does not exist");
    }

    pcl::PointCloud<pcl::PointNormal> cloud;
    cloud.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3f p = points.positions[i].cast<float>();
        const Eigen::Vector3f n = points.normals[i].cast<float>();
        if (!p.allFinite() || !n.allFinite()) {
            throw InputError(path, "point " + std::to_string(i) +
                                       " is not finite in float32; PCD stores finite float32 "
                                       "positions and normals");
        }
        pcl::PointNormal& q = cloud[i];
        q.x = p.x(), q.y = p.y(), q.z = p.z();
        q.normal_x = n.x(), q.normal_y = n.y(), q.normal_z = n.z();
        q.curvature = 0.0f;
    }

    const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
    int result = -1;
    std::string detail;
    {
        QuietPcl quiet;
        try {
            result = pcl::io::savePCDFileBinary(temporary, cloud);
        } catch (const std::exception& e) {
            detail = std::string(": ") + e.what();
        }
    }
    if (result != 0) {
        std::filesystem::remove(temporary, ec);
        throw InputError(path,
                         "cannot be written (PCL failed to write " + temporary + detail + ")");
    }
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
        const std::string reason = ec.message();
        std::filesystem::remove(temporary, ec);
        throw InputError(path,
                         "cannot be written: renaming " + temporary + " failed (" + reason + ")");
    }
}

}  // namespace fcgrasp
