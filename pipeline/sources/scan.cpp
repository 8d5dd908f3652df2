#include "pipeline/sources/scan.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>

#include "grasp/error.hpp"
#include "pipeline/io/pcd_header.hpp"

namespace fcgrasp {

namespace {

constexpr double kMinNormalLength = 1e-6;
// A PLY header is a few hundred bytes; the cap stops a binary file without newlines from being
// read whole as "header".
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

// PCL prints its own diagnostics for every failure; ours are more specific.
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

std::string vector_text(const Eigen::Vector3d& v) {
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "[%g, %g, %g]", v.x(), v.y(), v.z());
    return buffer;
}

std::string format_double(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

std::vector<std::string> split(const std::string& line) {
    std::istringstream in(line);
    std::vector<std::string> tokens;
    for (std::string token; in >> token;) tokens.push_back(token);
    return tokens;
}

std::string join(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& name : names) out += (out.empty() ? "" : " ") + name;
    return out.empty() ? "(none)" : out;
}

std::size_t index_of(const std::vector<std::string>& names, const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

/// Points in the file's frame and units, before validation, scaling and the pose.
struct RawScan {
    std::vector<Eigen::Vector3d> positions;
    std::vector<Eigen::Vector3d> normals;  ///< empty when the file has none
    std::uint32_t width = 0, height = 1;
    bool had_viewpoint = false;
    Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();  ///< file units
};

// Which of a file's fields are the position and the normal, all three or none for normals.
struct FieldPicks {
    std::array<std::size_t, 3> position{};
    std::optional<std::array<std::size_t, 3>> normal;
};

FieldPicks pick_fields(const std::string& path, const std::vector<std::string>& names,
                       const std::array<const char*, 3>& position_names,
                       const std::array<const char*, 3>& normal_names) {
    FieldPicks picks;
    std::vector<std::string> missing;
    for (std::size_t k = 0; k < 3; ++k) {
        picks.position[k] = index_of(names, position_names[k]);
        if (picks.position[k] == names.size()) missing.push_back(position_names[k]);
    }
    if (!missing.empty()) {
        throw InputError(path, "missing field(s) " + join(missing) + "; the file has " +
                                   join(names) + " but x y z are needed");
    }
    std::array<std::size_t, 3> normal{};
    std::vector<std::string> present;
    missing.clear();
    for (std::size_t k = 0; k < 3; ++k) {
        normal[k] = index_of(names, normal_names[k]);
        (normal[k] == names.size() ? missing : present).push_back(normal_names[k]);
    }
    if (!present.empty() && !missing.empty()) {
        throw InputError(path, "has normal field(s) " + join(present) + " but not " +
                                   join(missing) + "; normals need all three or none");
    }
    if (missing.empty()) picks.normal = normal;
    return picks;
}

// ---------------------------------------------------------------------------------------------
// PCD

RawScan read_pcd(const std::string& path, std::uint64_t file_size) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    const PcdHeader header = parse_pcd_header(path, in);
    if (header.points == 0) throw InputError(path, "has 0 points; a scan needs at least one");
    const FieldPicks picks =
        pick_fields(path, header.fields, {"x", "y", "z"}, {"normal_x", "normal_y", "normal_z"});
    std::vector<std::size_t> used(picks.position.begin(), picks.position.end());
    if (picks.normal) used.insert(used.end(), picks.normal->begin(), picks.normal->end());
    for (const std::size_t f : used) {
        if (header.types[f] != 'F' || (header.sizes[f] != 4 && header.sizes[f] != 8) ||
            header.counts[f] != 1) {
            throw InputError(path, "field " + header.fields[f] + " is TYPE " + header.types[f] +
                                       " SIZE " + std::to_string(header.sizes[f]) + " COUNT " +
                                       std::to_string(header.counts[f]) +
                                       "; coordinates and normals must be TYPE F SIZE 4 or 8 "
                                       "COUNT 1");
        }
    }
    check_pcd_data(path, header, in, file_size);
    in.close();

    pcl::PCLPointCloud2 blob;
    Eigen::Vector4f origin = Eigen::Vector4f::Zero();
    Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
    {
        QuietPcl quiet;
        pcl::PCDReader reader;
        int result = -1;
        int version = 0;
        try {
            result = reader.read(path, blob, origin, orientation, version);
        } catch (const std::exception& e) {
            throw InputError(path, std::string("PCL could not read the file: ") + e.what());
        }
        if (result != 0) {
            throw InputError(path, "PCL could not read the " + header.data +
                                       " data (corrupt or inconsistent with the header)");
        }
    }
    const std::uint64_t count = static_cast<std::uint64_t>(blob.width) * blob.height;
    if (count != header.points || blob.data.size() < count * blob.point_step) {
        throw InputError(path, "PCL read " + std::to_string(count) +
                                   " points but the header declares " +
                                   std::to_string(header.points));
    }

    const auto offset_of = [&](std::size_t field) -> std::pair<std::uint32_t, bool> {
        for (const pcl::PCLPointField& f : blob.fields) {
            if (f.name == header.fields[field]) {
                return {f.offset, f.datatype == pcl::PCLPointField::FLOAT64};
            }
        }
        throw InputError(path, "PCL did not read field " + header.fields[field]);
    };
    const auto reader_for = [&](std::size_t field) {
        const auto [offset, is_double] = offset_of(field);
        const std::uint8_t* base = blob.data.data() + offset;
        const std::size_t step = blob.point_step;
        return [base, step, is_double = is_double](std::size_t i) -> double {
            if (is_double) {
                double v;
                std::memcpy(&v, base + i * step, sizeof v);
                return v;
            }
            float v;
            std::memcpy(&v, base + i * step, sizeof v);
            return v;
        };
    };
    RawScan raw;
    raw.width = blob.width;
    raw.height = blob.height;
    const auto px = reader_for(picks.position[0]), py = reader_for(picks.position[1]),
               pz = reader_for(picks.position[2]);
    raw.positions.resize(count);
    for (std::size_t i = 0; i < count; ++i) raw.positions[i] = {px(i), py(i), pz(i)};
    if (picks.normal) {
        const auto nx = reader_for((*picks.normal)[0]), ny = reader_for((*picks.normal)[1]),
                   nz = reader_for((*picks.normal)[2]);
        raw.normals.resize(count);
        for (std::size_t i = 0; i < count; ++i) raw.normals[i] = {nx(i), ny(i), nz(i)};
    }
    raw.had_viewpoint = origin.head<3>() != Eigen::Vector3f::Zero() ||
                        orientation.coeffs() != Eigen::Quaternionf::Identity().coeffs();
    raw.viewpoint = origin.head<3>().cast<double>();
    return raw;
}

// ---------------------------------------------------------------------------------------------
// PLY (point sets)

struct PlyProperty {
    std::string name;
    std::string type;       ///< scalar type, or the item type of a list
    std::string list_type;  ///< count type of a list, empty for a scalar
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

std::size_t ply_type_size(const std::string& type) {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "int32" || type == "uint32" || type == "float" ||
        type == "float32") {
        return 4;
    }
    if (type == "double" || type == "float64") return 8;
    return 0;
}

// Reads one binary scalar of `type` at `data` (bounds checked by the caller).
double ply_binary_value(const char* data, const std::string& type, bool big_endian) {
    unsigned char bytes[8];
    const std::size_t size = ply_type_size(type);
    std::memcpy(bytes, data, size);
    if (big_endian) std::reverse(bytes, bytes + size);
    const auto as = [&](auto value) {
        std::memcpy(&value, bytes, sizeof value);
        return static_cast<double>(value);
    };
    if (type == "char" || type == "int8") return as(std::int8_t{});
    if (type == "uchar" || type == "uint8") return as(std::uint8_t{});
    if (type == "short" || type == "int16") return as(std::int16_t{});
    if (type == "ushort" || type == "uint16") return as(std::uint16_t{});
    if (type == "int" || type == "int32") return as(std::int32_t{});
    if (type == "uint" || type == "uint32") return as(std::uint32_t{});
    if (type == "float" || type == "float32") return as(float{});
    return as(double{});
}

std::string read_whole_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

struct PlyHeader {
    std::string format;
    std::vector<PlyElement> elements;
    std::size_t data_offset = 0;  ///< bytes before the data
    std::size_t lines = 0;        ///< header lines, end_header included
};

/// Parses the PLY header at the start of `text` (at most kMaxHeaderBytes are looked at).
PlyHeader parse_ply_header(const std::string& path, const std::string& text) {
    std::size_t pos = 0, line_number = 0;
    const auto next_line = [&](std::string& line) {
        if (pos >= text.size() || pos > kMaxHeaderBytes) return false;
        const std::size_t end = text.find('\n', pos);
        const std::size_t stop = end == std::string::npos ? text.size() : end;
        line = text.substr(pos, stop - pos);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        pos = end == std::string::npos ? text.size() : end + 1;
        ++line_number;
        return true;
    };
    std::string line;
    if (!next_line(line) || line != "ply") {
        throw InputError(path, "does not start with 'ply'; expected a PLY file");
    }
    std::string format;
    std::vector<PlyElement> elements;
    bool ended = false;
    while (!ended) {
        if (!next_line(line)) {
            throw InputError(path, "the PLY header ends without 'end_header' (after " +
                                       std::to_string(line_number) + " lines)");
        }
        const std::vector<std::string> tokens = split(line);
        const std::string where = "header line " + std::to_string(line_number) + ": ";
        if (tokens.empty() || tokens[0] == "comment" || tokens[0] == "obj_info") continue;
        if (tokens[0] == "end_header") {
            ended = true;
        } else if (tokens[0] == "format") {
            if (tokens.size() != 3 ||
                (tokens[1] != "ascii" && tokens[1] != "binary_little_endian" &&
                 tokens[1] != "binary_big_endian")) {
                throw InputError(path, where +
                                           "format must be ascii, binary_little_endian or "
                                           "binary_big_endian, found '" +
                                           line + "'");
            }
            format = tokens[1];
        } else if (tokens[0] == "element") {
            PlyElement element;
            if (tokens.size() != 3 || !parse_u64(tokens[2], element.count)) {
                throw InputError(path,
                                 where + "expected 'element <name> <count>', found '" + line + "'");
            }
            element.name = tokens[1];
            elements.push_back(element);
        } else if (tokens[0] == "property") {
            if (elements.empty()) throw InputError(path, where + "property before any element");
            PlyProperty property;
            const bool list = tokens.size() == 5 && tokens[1] == "list";
            if (!list && tokens.size() != 3) {
                throw InputError(path, where +
                                           "expected 'property <type> <name>' or 'property "
                                           "list <count type> <item type> <name>', found '" +
                                           line + "'");
            }
            property.list_type = list ? tokens[2] : "";
            property.type = list ? tokens[3] : tokens[1];
            property.name = list ? tokens[4] : tokens[2];
            for (const std::string& type : {property.list_type, property.type}) {
                if (!type.empty() && ply_type_size(type) == 0) {
                    throw InputError(path, where + "unknown PLY type '" + type + "'");
                }
            }
            elements.back().properties.push_back(property);
        } else {
            throw InputError(path, where + "unknown header entry '" + tokens[0] + "'");
        }
    }
    if (format.empty()) throw InputError(path, "the PLY header has no format line");
    PlyHeader header;
    header.format = format;
    header.elements = std::move(elements);
    header.data_offset = pos;
    header.lines = line_number;
    return header;
}

RawScan read_ply(const std::string& path) {
    const std::string text = read_whole_file(path);
    const PlyHeader header = parse_ply_header(path, text);
    const std::string& format = header.format;
    const std::vector<PlyElement>& elements = header.elements;
    std::size_t pos = header.data_offset, line_number = header.lines;

    std::size_t vertex_index = elements.size();
    for (std::size_t e = 0; e < elements.size(); ++e) {
        if (elements[e].name == "vertex") vertex_index = e;
        if ((elements[e].name == "face" || elements[e].name == "tristrips") &&
            elements[e].count > 0) {
            throw InputError(path, "has " + std::to_string(elements[e].count) + " " +
                                       elements[e].name +
                                       " entries; this is a mesh, expected a point set (load "
                                       "meshes with the mesh source)");
        }
    }
    if (vertex_index == elements.size()) {
        throw InputError(path, "has no 'vertex' element; expected a PLY point set");
    }
    const PlyElement& vertex = elements[vertex_index];
    std::vector<std::string> names;
    for (const PlyProperty& p : vertex.properties) names.push_back(p.name);
    const FieldPicks picks = pick_fields(path, names, {"x", "y", "z"}, {"nx", "ny", "nz"});
    std::array<std::size_t, 6> wanted{};
    std::copy(picks.position.begin(), picks.position.end(), wanted.begin());
    if (picks.normal) std::copy(picks.normal->begin(), picks.normal->end(), wanted.begin() + 3);
    for (std::size_t k = 0; k < (picks.normal ? 6u : 3u); ++k) {
        if (!vertex.properties[wanted[k]].list_type.empty()) {
            throw InputError(path, "vertex property " + vertex.properties[wanted[k]].name +
                                       " is a list; coordinates and normals must be scalars");
        }
    }
    if (vertex.count == 0) throw InputError(path, "has 0 vertices; a scan needs at least one");
    if (vertex.count > 0xffffffffULL) {
        throw InputError(path, "has " + std::to_string(vertex.count) +
                                   " vertices; at most 2^32 - 1 are supported");
    }

    RawScan raw;
    raw.width = static_cast<std::uint32_t>(vertex.count);
    // Reserved by what the file can hold, so a lying count cannot allocate.
    const std::size_t room = (text.size() - pos) / 2;
    raw.positions.reserve(std::min<std::uint64_t>(vertex.count, room));
    if (picks.normal) raw.normals.reserve(std::min<std::uint64_t>(vertex.count, room));
    std::vector<double> values(vertex.properties.size());
    const auto store = [&]() {
        raw.positions.emplace_back(values[wanted[0]], values[wanted[1]], values[wanted[2]]);
        if (picks.normal) {
            raw.normals.emplace_back(values[wanted[3]], values[wanted[4]], values[wanted[5]]);
        }
    };

    if (format == "ascii") {
        std::size_t token_line = line_number + 1;
        const auto next_token = [&](std::string_view& token) {
            while (pos < text.size()) {
                const char c = text[pos];
                if (c == '\n') ++token_line;
                if (c != ' ' && c != '\t' && c != '\r' && c != '\n') break;
                ++pos;
            }
            if (pos >= text.size()) return false;
            const std::size_t start = pos;
            while (pos < text.size() && !std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
            token = std::string_view(text).substr(start, pos - start);
            return true;
        };
        for (std::size_t e = 0; e <= vertex_index; ++e) {
            const PlyElement& element = elements[e];
            for (std::uint64_t i = 0; i < element.count; ++i) {
                for (std::size_t p = 0; p < element.properties.size(); ++p) {
                    const PlyProperty& property = element.properties[p];
                    const auto where = [&]() {
                        return "line " + std::to_string(token_line) + ": " + element.name + " " +
                               std::to_string(i);
                    };
                    std::string_view token;
                    double value = 0.0;
                    if (!next_token(token)) {
                        throw InputError(path, "truncated: the data ends at " + element.name + " " +
                                                   std::to_string(i) + " of " +
                                                   std::to_string(element.count));
                    }
                    if (!parse_double(token, value)) {
                        throw InputError(
                            path, where() + ": '" + std::string(token) + "' is not a number");
                    }
                    if (!property.list_type.empty()) {
                        if (value < 0 || value != std::floor(value)) {
                            throw InputError(path, where() + ": list length '" +
                                                       std::string(token) + "' is not a count");
                        }
                        for (double k = 0; k < value; ++k) {
                            if (!next_token(token)) {
                                throw InputError(path, "truncated: the data ends in " +
                                                           element.name + " " + std::to_string(i));
                            }
                        }
                    }
                    // A declared float holds the float32 nearest to the text, as in binary.
                    const bool single = property.type == "float" || property.type == "float32";
                    if (single && std::abs(value) > std::numeric_limits<float>::max()) {
                        value = std::copysign(std::numeric_limits<double>::infinity(), value);
                    }
                    values[p] = single ? static_cast<double>(static_cast<float>(value)) : value;
                }
                if (e == vertex_index) store();
            }
        }
        return raw;
    }

    const bool big_endian = format == "binary_big_endian";
    const auto require = [&](std::size_t bytes, const std::string& element, std::uint64_t i) {
        if (bytes > text.size() - pos) {
            throw InputError(
                path, "truncated: the binary data ends in " + element + " " + std::to_string(i));
        }
    };
    for (std::size_t e = 0; e <= vertex_index; ++e) {
        const PlyElement& element = elements[e];
        for (std::uint64_t i = 0; i < element.count; ++i) {
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& property = element.properties[p];
                if (property.list_type.empty()) {
                    const std::size_t size = ply_type_size(property.type);
                    require(size, element.name, i);
                    values[p] = ply_binary_value(text.data() + pos, property.type, big_endian);
                    pos += size;
                    continue;
                }
                const std::size_t count_size = ply_type_size(property.list_type);
                require(count_size, element.name, i);
                const double length =
                    ply_binary_value(text.data() + pos, property.list_type, big_endian);
                pos += count_size;
                if (length < 0) {
                    throw InputError(
                        path, element.name + " " + std::to_string(i) + ": negative list length");
                }
                const std::size_t bytes =
                    static_cast<std::size_t>(length) * ply_type_size(property.type);
                require(bytes, element.name, i);
                pos += bytes;
            }
            if (e == vertex_index) store();
        }
    }
    return raw;
}

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

}  // namespace

ScanHeader read_scan_header(const std::string& path) {
    ScanHeader out;
    const std::string ext = lower_extension(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    if (ext == ".pcd") {
        const PcdHeader h = parse_pcd_header(path, in);
        out.normals = h.find("normal_x") < h.fields.size() &&
                      h.find("normal_y") < h.fields.size() && h.find("normal_z") < h.fields.size();
        const std::vector<double> identity = {0, 0, 0, 1, 0, 0, 0};
        out.viewpoint = !h.viewpoint.empty() && h.viewpoint != identity;
        out.width = static_cast<std::uint32_t>(h.width);
        out.height = static_cast<std::uint32_t>(h.height);
        out.points = h.points;
        return out;
    }
    if (ext != ".ply") {
        throw InputError(path, "unknown scan extension '" + ext + "'; expected .pcd or .ply");
    }
    std::string text(kMaxHeaderBytes + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    const PlyHeader h = parse_ply_header(path, text);
    for (const PlyElement& e : h.elements) {
        if (e.name != "vertex") continue;
        std::size_t found = 0;
        for (const PlyProperty& p : e.properties)
            found += p.name == "nx" || p.name == "ny" || p.name == "nz";
        out.normals = found == 3;
        out.points = e.count;
        out.width = static_cast<std::uint32_t>(std::min<std::uint64_t>(e.count, 0xffffffffu));
    }
    return out;
}

void ScanParams::validate() const {
    if (!std::isfinite(scale) || scale <= 0.0) {
        throw InputError("scale", "= " + format_double(scale) +
                                      " must be finite and > 0 (file units to metres, e.g. "
                                      "0.001 for millimetres)");
    }
    if (T_world_scan && !T_world_scan->matrix().allFinite()) {
        throw InputError("T_world_scan", "has non-finite entries; a pose must be finite");
    }
}

Scan load_scan(const std::string& path, const ScanParams& params) {
    params.validate();
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) {
        throw InputError(path, "file not found; expected a scan (.pcd or .ply point set)");
    }
    if (!std::filesystem::is_regular_file(status)) {
        throw InputError(path, "is not a regular file; expected a scan (.pcd or .ply)");
    }
    const std::uint64_t file_size = std::filesystem::file_size(path, ec);
    if (ec) throw InputError(path, "cannot read its size (" + ec.message() + ")");
    const std::string ext = lower_extension(path);
    RawScan raw;
    if (ext == ".pcd") {
        raw = read_pcd(path, file_size);
    } else if (ext == ".ply") {
        raw = read_ply(path);
    } else {
        throw InputError(path, "unknown scan extension '" + ext + "'; expected .pcd or .ply");
    }

    const Eigen::Isometry3d T = params.T_world_scan.value_or(Eigen::Isometry3d::Identity());
    const bool organised = raw.height > 1;
    const bool with_normals = !raw.normals.empty();
    Scan scan;
    scan.had_viewpoint = raw.had_viewpoint;
    scan.width = raw.width;
    scan.height = raw.height;
    Cloud& cloud = scan.cloud;
    cloud.positions.reserve(raw.positions.size());
    if (with_normals) cloud.normals.reserve(raw.positions.size());
    for (std::size_t i = 0; i < raw.positions.size(); ++i) {
        const Eigen::Vector3d& p = raw.positions[i];
        bool valid = p.allFinite();
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        if (with_normals) {
            n = raw.normals[i];
            valid = valid && n.allFinite();
            if (valid && n.norm() < kMinNormalLength) {
                throw InputError(path, "point " + std::to_string(i) +
                                           " has a zero-length normal; normals must have "
                                           "length >= 1e-6 (or be NaN when unknown)");
            }
        }
        const Eigen::Vector3d world = T * (params.scale * p);
        if (valid && !world.cast<float>().allFinite()) {
            throw InputError(path, "point " + std::to_string(i) + " " + vector_text(world) +
                                       " m does not fit in float32 coordinates");
        }
        if (!valid) {
            ++(organised ? scan.holes : scan.dropped_non_finite);
            continue;
        }
        cloud.positions.push_back(world.cast<float>());
        if (with_normals) cloud.normals.push_back((T.linear() * n).normalized().cast<float>());
    }
    if (params.viewpoint) {
        Sensor sensor;
        sensor.T_world_sensor = T * Eigen::Translation3d(params.scale * *params.viewpoint);
        cloud.sensors.push_back(sensor);
    } else if (params.T_world_scan || raw.had_viewpoint) {
        Sensor sensor;
        sensor.T_world_sensor = T * Eigen::Translation3d(params.scale * raw.viewpoint);
        // A pose alone only assumes the sensor at the scan frame's origin.
        sensor.position_known = raw.had_viewpoint;
        cloud.sensors.push_back(sensor);
    }
    return scan;
}

Cloud fuse_scans(const std::vector<Cloud>& scans) {
    Cloud out;
    for (const Cloud& scan : scans) out.append(scan);
    return out;
}

}  // namespace fcgrasp
