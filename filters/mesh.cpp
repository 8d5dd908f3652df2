#include "filters/mesh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <random>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>

#include "filters/raycast_scene.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

// ---------------------------------------------------------------------------------------------
// Shared helpers

// Shortest text that reads back as the same double, so messages neither hide nor invent digits.
std::string format_double(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

std::string line_prefix(std::size_t line) {
    return line == 0 ? std::string() : "line " + std::to_string(line) + ": ";
}

std::string quote_text(std::string_view text) {
    constexpr std::size_t kMax = 40;
    std::string shown(text.substr(0, kMax));
    if (text.size() > kMax) shown += "...";
    return "'" + shown + "'";
}

bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

void split_tokens(std::string_view line, std::vector<std::string_view>& tokens) {
    tokens.clear();
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && is_space(line[i])) ++i;
        const std::size_t start = i;
        while (i < line.size() && !is_space(line[i])) ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
}

// Iterates over '\n'-terminated lines, counting them (1-based) for error messages.
class LineReader {
  public:
    LineReader(std::string_view text, std::size_t start = 0, std::size_t first_line = 1)
        : text_(text), pos_(start), next_line_(first_line) {}

    bool next(std::string_view& line) {
        if (pos_ >= text_.size()) return false;
        const std::size_t end = text_.find('\n', pos_);
        const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
        line = text_.substr(pos_, stop - pos_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos_ = end == std::string_view::npos ? text_.size() : end + 1;
        number_ = next_line_++;
        return true;
    }
    std::size_t number() const { return number_; }
    std::size_t position() const { return pos_; }

  private:
    std::string_view text_;
    std::size_t pos_;
    std::size_t next_line_;
    std::size_t number_ = 0;
};

// std::from_chars is locale independent (strtod is not) and rejects trailing garbage.
bool parse_double(std::string_view token, double& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(token.data(), end, value);
    return result.ec == std::errc() && result.ptr == end;
}

bool parse_int(std::string_view token, std::int64_t& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(token.data(), end, value);
    return result.ec == std::errc() && result.ptr == end;
}

void check_mesh_file(const std::string& path, const std::string& expected) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (!std::filesystem::exists(status)) {
        throw InputError(path, "file not found; expected " + expected);
    }
    if (std::filesystem::is_directory(status)) {
        throw InputError(path, "is a directory; expected " + expected);
    }
}

std::string read_whole_file(const std::string& path) {
    check_mesh_file(path, "a mesh file (.ply, .obj or .stl)");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(path, "read error while loading the file");
    return data;
}

// Collects vertices and polygons from any format, then checks indices and triangulates in one
// place so every format reports the same errors.
class MeshBuilder {
  public:
    /// `base` is added to vertex and face numbers in messages: 1 for OBJ, whose indices are
    /// 1-based, so that the numbers match what the user sees in the file.
    MeshBuilder(const std::string& path, double scale, int base = 0)
        : path_(path), scale_(scale), base_(base) {}

    const std::string& path() const { return path_; }
    std::size_t vertex_count() const { return vertices_.size(); }
    std::size_t polygon_count() const { return polygons_.size(); }

    void add_vertex(double x, double y, double z, std::size_t line) {
        const Eigen::Vector3d v = Eigen::Vector3d(x, y, z) * scale_;
        if (!v.allFinite()) {
            throw InputError(
                path_,
                line_prefix(line) + "vertex " + std::to_string(vertices_.size() + base_) +
                    " has a non-finite coordinate (" + format_double(x) + " " + format_double(y) +
                    " " + format_double(z) +
                    (scale_ != 1.0 ? " times scale " + format_double(scale_) : std::string()) +
                    "); all coordinates must be finite numbers");
        }
        vertices_.push_back(v);
    }

    void begin_polygon(std::size_t line) { polygons_.push_back({indices_.size(), 0, line}); }
    void add_index(std::int64_t index) {
        indices_.push_back(index);
        ++polygons_.back().size;
    }

    void reserve_vertices(std::uint64_t n) { vertices_.reserve(static_cast<std::size_t>(n)); }

    TriangleMesh finish() {
        if (vertices_.size() > std::numeric_limits<std::uint32_t>::max()) {
            throw InputError(path_, "has " + std::to_string(vertices_.size()) +
                                        " vertices; at most 4294967295 are supported");
        }
        TriangleMesh mesh;
        std::size_t triangles = 0;
        for (const Polygon& poly : polygons_) triangles += poly.size >= 3 ? poly.size - 2 : 0;
        mesh.faces.reserve(triangles);
        const auto n_vertices = static_cast<std::int64_t>(vertices_.size());
        for (std::size_t f = 0; f < polygons_.size(); ++f) {
            const Polygon& poly = polygons_[f];
            const auto where = [&]() {
                return line_prefix(poly.line) + "face " + std::to_string(f + base_);
            };
            if (poly.size < 3) {
                throw InputError(path_, where() + " has " + std::to_string(poly.size) +
                                            " vertex indices; a face needs at least 3");
            }
            for (std::size_t k = 0; k < poly.size; ++k) {
                const std::int64_t index = indices_[poly.offset + k];
                if (index < 0 || index >= n_vertices) {
                    throw InputError(path_,
                                     where() + " indexes vertex " + std::to_string(index + base_) +
                                         " but there are " + std::to_string(vertices_.size()) +
                                         " vertices (valid: " + std::to_string(base_) + " to " +
                                         std::to_string(n_vertices - 1 + base_) + ")");
                }
            }
            const auto first = static_cast<std::uint32_t>(indices_[poly.offset]);
            for (std::size_t k = 1; k + 1 < poly.size; ++k) {
                mesh.faces.push_back({first, static_cast<std::uint32_t>(indices_[poly.offset + k]),
                                      static_cast<std::uint32_t>(indices_[poly.offset + k + 1])});
            }
        }
        if (mesh.faces.empty()) {
            throw InputError(path_, "has no faces (" + std::to_string(vertices_.size()) +
                                        " vertices); a triangle or polygon mesh is needed");
        }
        mesh.vertices = std::move(vertices_);
        return mesh;
    }

  private:
    struct Polygon {
        std::size_t offset;
        std::size_t size;
        std::size_t line;  // 0 for binary input
    };
    std::string path_;
    double scale_;
    std::int64_t base_;
    std::vector<Eigen::Vector3d> vertices_;
    std::vector<std::int64_t> indices_;
    std::vector<Polygon> polygons_;
};

// ---------------------------------------------------------------------------------------------
// PLY

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool parse_ply_type(std::string_view name, PlyType& type) {
    static const std::pair<const char*, PlyType> kNames[] = {
        {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},
        {"uchar", PlyType::kUint8},    {"uint8", PlyType::kUint8},
        {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
        {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},
        {"int", PlyType::kInt32},      {"int32", PlyType::kInt32},
        {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
        {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
        {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64},
    };
    for (const auto& [text, value] : kNames) {
        if (name == text) {
            type = value;
            return true;
        }
    }
    return false;
}

const char* ply_type_name(PlyType type) {
    switch (type) {
        case PlyType::kInt8:
            return "char";
        case PlyType::kUint8:
            return "uchar";
        case PlyType::kInt16:
            return "short";
        case PlyType::kUint16:
            return "ushort";
        case PlyType::kInt32:
            return "int";
        case PlyType::kUint32:
            return "uint";
        case PlyType::kFloat32:
            return "float";
        case PlyType::kFloat64:
            return "double";
    }
    return "?";
}

std::size_t ply_type_size(PlyType type) {
    switch (type) {
        case PlyType::kInt8:
        case PlyType::kUint8:
            return 1;
        case PlyType::kInt16:
        case PlyType::kUint16:
            return 2;
        case PlyType::kInt32:
        case PlyType::kUint32:
        case PlyType::kFloat32:
            return 4;
        case PlyType::kFloat64:
            return 8;
    }
    return 0;
}

bool is_integer_type(PlyType type) {
    return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

void integer_range(PlyType type, std::int64_t& lo, std::int64_t& hi) {
    switch (type) {
        case PlyType::kInt8:
            lo = -128, hi = 127;
            return;
        case PlyType::kUint8:
            lo = 0, hi = 255;
            return;
        case PlyType::kInt16:
            lo = -32768, hi = 32767;
            return;
        case PlyType::kUint16:
            lo = 0, hi = 65535;
            return;
        case PlyType::kInt32:
            lo = -2147483648LL, hi = 2147483647LL;
            return;
        case PlyType::kUint32:
            lo = 0, hi = 4294967295LL;
            return;
        default:
            lo = std::numeric_limits<std::int64_t>::min(),
            hi = std::numeric_limits<std::int64_t>::max();
            return;
    }
}

struct PlyProperty {
    std::string name;
    bool is_list = false;
    PlyType count_type = PlyType::kUint8;  // lists only
    PlyType value_type = PlyType::kFloat32;
};

enum class PlyRole { kSkip, kVertex, kFace };

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
    PlyRole role = PlyRole::kSkip;
    int coord_property[3] = {-1, -1, -1};  // vertex: property index of x, y, z
    int index_property = -1;               // face: property index of the index list
};

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyHeader {
    PlyFormat format = PlyFormat::kAscii;
    std::vector<PlyElement> elements;
    std::size_t data_offset = 0;
    std::size_t data_first_line = 0;
};

PlyHeader parse_ply_header(const std::string& path, std::string_view data) {
    PlyHeader header;
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    if (!lines.next(line) || line != "ply") {
        throw InputError(
            path, "line 1: expected 'ply', found " + quote_text(line) + "; this is not a PLY file");
    }
    bool have_format = false;
    bool ended = false;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        if (tokens.empty()) continue;
        const std::string_view key = tokens[0];
        if (key == "comment" || key == "obj_info") continue;
        if (key == "end_header") {
            ended = true;
            break;
        }
        if (key == "format") {
            if (tokens.size() != 3) {
                throw InputError(path, where +
                                           "expected 'format <ascii|binary_little_endian|"
                                           "binary_big_endian> 1.0', found " +
                                           quote_text(line));
            }
            if (tokens[1] == "ascii") {
                header.format = PlyFormat::kAscii;
            } else if (tokens[1] == "binary_little_endian") {
                header.format = PlyFormat::kBinaryLittleEndian;
            } else if (tokens[1] == "binary_big_endian") {
                header.format = PlyFormat::kBinaryBigEndian;
            } else {
                throw InputError(path, where + "unknown format " + quote_text(tokens[1]) +
                                           "; expected ascii, binary_little_endian or "
                                           "binary_big_endian");
            }
            have_format = true;
        } else if (key == "element") {
            std::int64_t count = 0;
            if (tokens.size() != 3 || !parse_int(tokens[2], count) || count < 0) {
                throw InputError(path, where + "expected 'element <name> <count >= 0>', found " +
                                           quote_text(line));
            }
            PlyElement element;
            element.name = std::string(tokens[1]);
            element.count = static_cast<std::uint64_t>(count);
            header.elements.push_back(std::move(element));
        } else if (key == "property") {
            if (header.elements.empty()) {
                throw InputError(path, where + "property before any element line");
            }
            PlyProperty prop;
            if (tokens.size() == 5 && tokens[1] == "list") {
                prop.is_list = true;
                if (!parse_ply_type(tokens[2], prop.count_type) ||
                    !parse_ply_type(tokens[3], prop.value_type)) {
                    throw InputError(path, where + "unknown type in " + quote_text(line) +
                                               "; expected char, uchar, short, ushort, int, "
                                               "uint, float or double");
                }
                if (!is_integer_type(prop.count_type)) {
                    throw InputError(path, where +
                                               "list count type must be an integer type, "
                                               "found " +
                                               std::string(tokens[2]));
                }
                prop.name = std::string(tokens[4]);
            } else if (tokens.size() == 3 && tokens[1] != "list") {
                if (!parse_ply_type(tokens[1], prop.value_type)) {
                    throw InputError(path, where + "unknown property type " +
                                               quote_text(tokens[1]) +
                                               "; expected char, uchar, short, ushort, int, "
                                               "uint, float or double");
                }
                prop.name = std::string(tokens[2]);
            } else {
                throw InputError(path, where +
                                           "expected 'property <type> <name>' or 'property "
                                           "list <count type> <value type> <name>', found " +
                                           quote_text(line));
            }
            header.elements.back().properties.push_back(std::move(prop));
        } else {
            throw InputError(path, where + "unexpected header line " + quote_text(line));
        }
    }
    if (!ended) throw InputError(path, "the PLY header has no end_header line");
    if (!have_format) throw InputError(path, "the PLY header has no format line");
    header.data_offset = lines.position();
    header.data_first_line = lines.number() + 1;

    bool have_vertex = false;
    bool have_face = false;
    for (PlyElement& element : header.elements) {
        if (element.name == "vertex") {
            if (have_vertex) throw InputError(path, "the PLY header has two vertex elements");
            have_vertex = true;
            element.role = PlyRole::kVertex;
            static const char* kCoords[3] = {"x", "y", "z"};
            for (int c = 0; c < 3; ++c) {
                for (std::size_t p = 0; p < element.properties.size(); ++p) {
                    if (element.properties[p].name == kCoords[c]) {
                        element.coord_property[c] = static_cast<int>(p);
                    }
                }
                const int p = element.coord_property[c];
                if (p < 0) {
                    throw InputError(path, std::string("element vertex has no property ") +
                                               kCoords[c] + "; x, y and z are needed");
                }
                if (element.properties[static_cast<std::size_t>(p)].is_list) {
                    throw InputError(path, std::string("vertex property ") + kCoords[c] +
                                               " is a list; expected a scalar (float or double)");
                }
            }
        } else if (element.name == "face") {
            if (have_face) throw InputError(path, "the PLY header has two face elements");
            have_face = true;
            element.role = PlyRole::kFace;
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (prop.name == "vertex_indices" || prop.name == "vertex_index") {
                    if (!prop.is_list || !is_integer_type(prop.value_type)) {
                        throw InputError(path, "face property " + prop.name +
                                                   " must be a list of integers, e.g. 'property "
                                                   "list uchar int " +
                                                   prop.name + "'");
                    }
                    element.index_property = static_cast<int>(p);
                }
            }
            if (element.index_property < 0) {
                throw InputError(path,
                                 "element face has no list property vertex_indices (or "
                                 "vertex_index)");
            }
        }
    }
    if (!have_vertex) throw InputError(path, "the PLY header has no element vertex");
    if (!have_face) {
        throw InputError(path, "the PLY header has no element face; a triangle mesh is needed");
    }
    return header;
}

class PlyBinaryReader {
  public:
    PlyBinaryReader(std::string_view data, std::size_t pos, bool big_endian)
        : data_(data), pos_(pos), big_endian_(big_endian) {}

    bool has(std::size_t n) const { return data_.size() - pos_ >= n; }
    std::size_t remaining() const { return data_.size() - pos_; }

    // Callers check has() first.
    double read_double(PlyType type) {
        switch (type) {
            case PlyType::kFloat32: {
                const std::uint32_t bits = static_cast<std::uint32_t>(read_bits(4));
                float value;
                std::memcpy(&value, &bits, 4);
                return value;
            }
            case PlyType::kFloat64: {
                const std::uint64_t bits = read_bits(8);
                double value;
                std::memcpy(&value, &bits, 8);
                return value;
            }
            default:
                return static_cast<double>(read_int(type));
        }
    }

    std::int64_t read_int(PlyType type) {
        const std::uint64_t bits = read_bits(ply_type_size(type));
        switch (type) {
            case PlyType::kInt8:
                return static_cast<std::int8_t>(bits);
            case PlyType::kUint8:
                return static_cast<std::uint8_t>(bits);
            case PlyType::kInt16:
                return static_cast<std::int16_t>(bits);
            case PlyType::kUint16:
                return static_cast<std::uint16_t>(bits);
            case PlyType::kInt32:
                return static_cast<std::int32_t>(bits);
            case PlyType::kUint32:
                return static_cast<std::uint32_t>(bits);
            default:
                return 0;  // float lists are rejected in the header
        }
    }

    void skip(std::size_t n) { pos_ += n; }
    std::size_t position() const { return pos_; }

  private:
    std::uint64_t read_bits(std::size_t n) {
        std::uint64_t bits = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const auto byte = static_cast<std::uint64_t>(
                static_cast<unsigned char>(data_[pos_ + (big_endian_ ? i : n - 1 - i)]));
            bits = (bits << 8) | byte;
        }
        pos_ += n;
        return bits;
    }

    std::string_view data_;
    std::size_t pos_;
    bool big_endian_;
};

void read_ply_binary(const PlyHeader& header, std::string_view data, MeshBuilder& builder) {
    const std::string& path = builder.path();
    PlyBinaryReader reader(data, header.data_offset, header.format == PlyFormat::kBinaryBigEndian);
    for (const PlyElement& element : header.elements) {
        if (element.role == PlyRole::kVertex) {
            // Bounded by what the file can hold, so a lying count cannot force a huge allocation.
            std::size_t min_bytes = 0;
            for (const PlyProperty& prop : element.properties) {
                min_bytes += ply_type_size(prop.is_list ? prop.count_type : prop.value_type);
            }
            builder.reserve_vertices(
                std::min<std::uint64_t>(element.count, reader.remaining() / min_bytes));
        }
        for (std::uint64_t i = 0; i < element.count; ++i) {
            const auto truncated = [&]() {
                return InputError(path, "truncated binary data: the file ends inside element " +
                                            element.name + " " + std::to_string(i) + " of " +
                                            std::to_string(element.count) +
                                            " declared in the header");
            };
            double coords[3] = {0.0, 0.0, 0.0};
            if (element.role == PlyRole::kFace) builder.begin_polygon(0);
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (!prop.is_list) {
                    const std::size_t size = ply_type_size(prop.value_type);
                    if (!reader.has(size)) throw truncated();
                    if (element.role == PlyRole::kVertex) {
                        for (int c = 0; c < 3; ++c) {
                            if (element.coord_property[c] == static_cast<int>(p)) {
                                coords[c] = reader.read_double(prop.value_type);
                                break;
                            }
                            if (c == 2) reader.skip(size);
                        }
                    } else {
                        reader.skip(size);
                    }
                    continue;
                }
                if (!reader.has(ply_type_size(prop.count_type))) throw truncated();
                const std::int64_t n = reader.read_int(prop.count_type);
                if (n < 0) {
                    throw InputError(path, "element " + element.name + " " + std::to_string(i) +
                                               ": list " + prop.name + " has negative length " +
                                               std::to_string(n));
                }
                const std::size_t bytes =
                    static_cast<std::size_t>(n) * ply_type_size(prop.value_type);
                if (!reader.has(bytes)) throw truncated();
                if (element.role == PlyRole::kFace &&
                    element.index_property == static_cast<int>(p)) {
                    for (std::int64_t k = 0; k < n; ++k) {
                        builder.add_index(reader.read_int(prop.value_type));
                    }
                } else {
                    reader.skip(bytes);
                }
            }
            if (element.role == PlyRole::kVertex)
                builder.add_vertex(coords[0], coords[1], coords[2], 0);
        }
    }
    if (reader.remaining() != 0) {
        throw InputError(path, std::to_string(reader.remaining()) +
                                   " bytes follow the last element declared in the header; the "
                                   "header and the data disagree");
    }
}

void read_ply_ascii(const PlyHeader& header, std::string_view data, MeshBuilder& builder) {
    const std::string& path = builder.path();
    LineReader lines(data, header.data_offset, header.data_first_line);
    std::string_view line;
    std::vector<std::string_view> tokens;
    for (const PlyElement& element : header.elements) {
        if (element.role == PlyRole::kVertex) {
            // Each value takes at least two characters; a lying count cannot force a huge
            // allocation.
            const std::size_t min_chars = 2 * element.properties.size();
            builder.reserve_vertices(std::min<std::uint64_t>(
                element.count, (data.size() - lines.position()) / min_chars));
        }
        for (std::uint64_t i = 0; i < element.count; ++i) {
            bool got = false;
            while ((got = lines.next(line))) {
                split_tokens(line, tokens);
                if (!tokens.empty()) break;
            }
            if (!got) {
                throw InputError(path, "truncated: the file ends before element " + element.name +
                                           " " + std::to_string(i) + " of " +
                                           std::to_string(element.count) +
                                           " declared in the header");
            }
            const std::string where = "line " + std::to_string(lines.number()) + ": element " +
                                      element.name + " " + std::to_string(i);
            std::size_t t = 0;
            const auto next_token = [&]() -> std::string_view {
                if (t >= tokens.size()) {
                    throw InputError(path, where + " has too few values (" +
                                               std::to_string(tokens.size()) +
                                               ") for its properties in the header");
                }
                return tokens[t++];
            };
            const auto parse_integer = [&](PlyType type, std::string_view token) {
                std::int64_t value = 0;
                std::int64_t lo = 0;
                std::int64_t hi = 0;
                integer_range(type, lo, hi);
                if (!parse_int(token, value) || value < lo || value > hi) {
                    throw InputError(path, where + ": " + quote_text(token) + " is not a valid " +
                                               ply_type_name(type) + " value");
                }
                return value;
            };
            const auto parse_scalar = [&](PlyType type, std::string_view token) {
                if (is_integer_type(type)) return static_cast<double>(parse_integer(type, token));
                double value = 0.0;
                if (!parse_double(token, value)) {
                    throw InputError(path, where + ": " + quote_text(token) + " is not a number");
                }
                return value;
            };
            double coords[3] = {0.0, 0.0, 0.0};
            if (element.role == PlyRole::kFace) builder.begin_polygon(lines.number());
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (!prop.is_list) {
                    const double value = parse_scalar(prop.value_type, next_token());
                    if (element.role == PlyRole::kVertex) {
                        for (int c = 0; c < 3; ++c) {
                            if (element.coord_property[c] == static_cast<int>(p)) coords[c] = value;
                        }
                    }
                    continue;
                }
                const std::int64_t n = parse_integer(prop.count_type, next_token());
                if (n < 0) {
                    throw InputError(path, where + ": list " + prop.name + " has negative length");
                }
                const bool is_index_list =
                    element.role == PlyRole::kFace && element.index_property == static_cast<int>(p);
                for (std::int64_t k = 0; k < n; ++k) {
                    const std::string_view token = next_token();
                    if (is_index_list) {
                        builder.add_index(parse_integer(prop.value_type, token));
                    } else {
                        parse_scalar(prop.value_type, token);
                    }
                }
            }
            if (t != tokens.size()) {
                throw InputError(path, where + " has " + std::to_string(tokens.size()) +
                                           " values, more than its properties in the header use (" +
                                           std::to_string(t) + ")");
            }
            if (element.role == PlyRole::kVertex) {
                builder.add_vertex(coords[0], coords[1], coords[2], lines.number());
            }
        }
    }
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (!tokens.empty()) {
            throw InputError(path, "line " + std::to_string(lines.number()) +
                                       ": unexpected data after the last element declared in the "
                                       "header");
        }
    }
}

TriangleMesh load_ply(const std::string& path, std::string_view data, double scale) {
    const PlyHeader header = parse_ply_header(path, data);
    MeshBuilder builder(path, scale);
    if (header.format == PlyFormat::kAscii) {
        read_ply_ascii(header, data, builder);
    } else {
        read_ply_binary(header, data, builder);
    }
    return builder.finish();
}

// ---------------------------------------------------------------------------------------------
// OBJ

TriangleMesh load_obj(const std::string& path, std::string_view data, double scale) {
    MeshBuilder builder(path, scale, 1);
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty() || tokens[0].front() == '#') continue;
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        if (tokens[0] == "v") {
            // x y z, optionally followed by w or by r g b (a common extension).
            if (tokens.size() < 4 || tokens.size() > 8) {
                throw InputError(path, where + "expected 'v x y z', found " + quote_text(line));
            }
            double xyz[3];
            for (std::size_t k = 1; k < tokens.size(); ++k) {
                double value = 0.0;
                if (!parse_double(tokens[k], value)) {
                    throw InputError(path, where + quote_text(tokens[k]) +
                                               " is not a number in vertex line " +
                                               quote_text(line));
                }
                if (k <= 3) xyz[k - 1] = value;
            }
            builder.add_vertex(xyz[0], xyz[1], xyz[2], lines.number());
        } else if (tokens[0] == "f") {
            const std::size_t face = builder.polygon_count() + 1;
            if (tokens.size() < 4) {
                throw InputError(path, where + "face " + std::to_string(face) + " has " +
                                           std::to_string(tokens.size() - 1) +
                                           " vertices; a face needs at least 3");
            }
            builder.begin_polygon(lines.number());
            for (std::size_t k = 1; k < tokens.size(); ++k) {
                // v, v/vt, v//vn or v/vt/vn: only the position index matters here.
                const std::string_view token = tokens[k];
                const std::string_view first = token.substr(0, token.find('/'));
                std::int64_t index = 0;
                if (!parse_int(first, index) || index == 0) {
                    throw InputError(path, where + "face " + std::to_string(face) + ": " +
                                               quote_text(token) +
                                               " is not a vertex reference (1-based index, or "
                                               "negative relative to the last vertex)");
                }
                if (index < 0) {
                    const auto defined = static_cast<std::int64_t>(builder.vertex_count());
                    if (-index > defined) {
                        throw InputError(
                            path, where + "face " + std::to_string(face) + " index " +
                                      std::to_string(index) + " refers before the first vertex (" +
                                      std::to_string(defined) + " vertices defined so far)");
                    }
                    builder.add_index(defined + index);
                } else {
                    builder.add_index(index - 1);
                }
            }
        }
        // Other statements (vn, vt, g, o, s, usemtl, mtllib, l, ...) carry nothing we use.
    }
    return builder.finish();
}

// ---------------------------------------------------------------------------------------------
// STL

// STL stores every triangle's corners separately; sharing equal corners gives an indexed mesh
// whose vertex count means the same as for PLY and OBJ.
class VertexMerger {
  public:
    explicit VertexMerger(MeshBuilder& builder) : builder_(builder) {}

    void add_corner(double x, double y, double z, std::size_t line) {
        Key key{{x + 0.0, y + 0.0, z + 0.0}};  // + 0.0 turns -0 into +0
        const auto [it, inserted] = index_.try_emplace(key, builder_.vertex_count());
        if (inserted) builder_.add_vertex(x, y, z, line);
        builder_.add_index(static_cast<std::int64_t>(it->second));
    }

  private:
    struct Key {
        double v[3];
        bool operator==(const Key& o) const {
            return v[0] == o.v[0] && v[1] == o.v[1] && v[2] == o.v[2];
        }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            std::uint64_t h = 1469598103934665603ULL;
            for (double d : k.v) {
                std::uint64_t bits;
                std::memcpy(&bits, &d, 8);
                h = (h ^ bits) * 1099511628211ULL;
                h ^= h >> 29;
            }
            return static_cast<std::size_t>(h);
        }
    };
    MeshBuilder& builder_;
    std::unordered_map<Key, std::size_t, KeyHash> index_;
};

TriangleMesh load_stl_binary(const std::string& path, std::string_view data, double scale) {
    if (data.size() < 84) {
        throw InputError(path, "is " + std::to_string(data.size()) +
                                   " bytes, too short for a binary STL (80-byte header and "
                                   "4-byte triangle count) and it does not start with 'solid'");
    }
    const auto byte = [&](std::size_t i) {
        return static_cast<std::uint32_t>(static_cast<unsigned char>(data[i]));
    };
    const auto read_u32 = [&](std::size_t at) {
        return byte(at) | (byte(at + 1) << 8) | (byte(at + 2) << 16) | (byte(at + 3) << 24);
    };
    const std::uint64_t n = read_u32(80);
    const std::uint64_t needed = 84 + 50 * n;
    if (data.size() != needed) {
        throw InputError(path, "binary STL header says " + std::to_string(n) +
                                   " triangles, which needs " + std::to_string(needed) +
                                   " bytes, but the file has " + std::to_string(data.size()) +
                                   (data.size() < needed ? " (truncated)" : ""));
    }
    MeshBuilder builder(path, scale);
    VertexMerger merger(builder);
    for (std::uint64_t t = 0; t < n; ++t) {
        const std::size_t base = static_cast<std::size_t>(84 + 50 * t + 12);  // skip the normal
        builder.begin_polygon(0);
        for (int c = 0; c < 3; ++c) {
            float xyz[3];
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t bits =
                    read_u32(base + static_cast<std::size_t>(12 * c + 4 * k));
                std::memcpy(&xyz[k], &bits, 4);
            }
            merger.add_corner(xyz[0], xyz[1], xyz[2], 0);
        }
    }
    return builder.finish();
}

TriangleMesh load_stl_ascii(const std::string& path, std::string_view data, double scale) {
    MeshBuilder builder(path, scale);
    VertexMerger merger(builder);
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    enum class State { kSolid, kFacet, kOuterLoop, kVertex, kEndFacet };
    State state = State::kSolid;
    int corners = 0;
    std::size_t facets = 0;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty()) continue;
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        const std::string_view key = tokens[0];
        const auto expect = [&](const char* what) {
            return InputError(path, where + "expected " + what + ", found " + quote_text(line));
        };
        switch (state) {
            case State::kSolid:
                if (key != "solid") throw expect("'solid'");
                state = State::kFacet;
                break;
            case State::kFacet:
                if (key == "endsolid") {
                    state = State::kSolid;
                } else if (key == "facet" && tokens.size() == 5 && tokens[1] == "normal") {
                    double ignored = 0.0;
                    for (std::size_t k = 2; k < 5; ++k) {
                        if (!parse_double(tokens[k], ignored))
                            throw expect("'facet normal nx ny nz'");
                    }
                    state = State::kOuterLoop;
                } else {
                    throw expect("'facet normal nx ny nz' or 'endsolid'");
                }
                break;
            case State::kOuterLoop:
                if (key != "outer" || tokens.size() != 2 || tokens[1] != "loop") {
                    throw expect("'outer loop'");
                }
                builder.begin_polygon(lines.number());
                corners = 0;
                state = State::kVertex;
                break;
            case State::kVertex:
                if (key == "vertex") {
                    double xyz[3];
                    if (tokens.size() != 4 || !parse_double(tokens[1], xyz[0]) ||
                        !parse_double(tokens[2], xyz[1]) || !parse_double(tokens[3], xyz[2])) {
                        throw expect("'vertex x y z'");
                    }
                    merger.add_corner(xyz[0], xyz[1], xyz[2], lines.number());
                    ++corners;
                } else if (key == "endloop") {
                    if (corners != 3) {
                        throw InputError(path, where + "facet " + std::to_string(facets) + " has " +
                                                   std::to_string(corners) +
                                                   " vertices; STL facets are triangles (3)");
                    }
                    state = State::kEndFacet;
                } else {
                    throw expect("'vertex x y z' or 'endloop'");
                }
                break;
            case State::kEndFacet:
                if (key != "endfacet") throw expect("'endfacet'");
                ++facets;
                state = State::kFacet;
                break;
        }
    }
    if (state != State::kSolid) {
        throw InputError(path, "truncated: the file ends inside solid (after " +
                                   std::to_string(facets) + " complete facets) without 'endsolid'");
    }
    return builder.finish();
}

TriangleMesh load_stl(const std::string& path, std::string_view data, double scale) {
    // Binary files may also begin with "solid", so the exact size of a binary layout decides.
    if (data.size() >= 84) {
        const auto byte = [&](std::size_t i) {
            return static_cast<std::uint64_t>(static_cast<unsigned char>(data[i]));
        };
        const std::uint64_t n = byte(80) | (byte(81) << 8) | (byte(82) << 16) | (byte(83) << 24);
        if (data.size() == 84 + 50 * n) return load_stl_binary(path, data, scale);
    }
    std::size_t start = 0;
    while (start < data.size() && is_space(data[start])) ++start;
    if (data.substr(start, 5) == "solid") return load_stl_ascii(path, data, scale);
    return load_stl_binary(path, data, scale);
}

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

// Same construction as in torus.cpp: independent of the standard library's distributions.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// ---------------------------------------------------------------------------------------------
// Orientation

// Face areas; throws for indices past the vertex list and non-finite areas.
std::vector<double> face_areas(const TriangleMesh& mesh) {
    const std::size_t n_vertices = mesh.vertices.size();
    std::vector<double> area(mesh.faces.size());
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        const auto& face = mesh.faces[f];
        for (std::uint32_t index : face) {
            if (index >= n_vertices) {
                throw InputError("mesh", "face " + std::to_string(f) + " indexes vertex " +
                                             std::to_string(index) + " but there are " +
                                             std::to_string(n_vertices) + " vertices");
            }
        }
        const Eigen::Vector3d& a = mesh.vertices[face[0]];
        area[f] = 0.5 * (mesh.vertices[face[1]] - a).cross(mesh.vertices[face[2]] - a).norm();
        if (!std::isfinite(area[f])) {
            throw InputError("mesh", "face " + std::to_string(f) +
                                         " has a non-finite area; vertices must be finite");
        }
    }
    return area;
}

// One id per distinct position (exact equality; -0 and +0 are the same), so that faces meeting
// at duplicated vertices (seams of UV maps, STL-like soups) are still neighbours.
std::vector<std::uint32_t> weld_vertices(const std::vector<Eigen::Vector3d>& vertices) {
    struct Key {
        double x, y, z;
        bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const {
            const std::hash<double> h;
            std::size_t seed = h(k.x);
            seed ^= h(k.y) + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
            seed ^= h(k.z) + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
            return seed;
        }
    };
    const auto positive_zero = [](double v) { return v == 0.0 ? 0.0 : v; };
    std::unordered_map<Key, std::uint32_t, KeyHash> ids;
    ids.reserve(vertices.size());
    std::vector<std::uint32_t> welded(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
        const Key key{positive_zero(vertices[i].x()), positive_zero(vertices[i].y()),
                      positive_zero(vertices[i].z())};
        welded[i] = ids.emplace(key, static_cast<std::uint32_t>(ids.size())).first->second;
    }
    return welded;
}

// Edge adjacency of the faces with area: slot 3·f + k is face f's edge from corner k to k + 1.
struct FaceGraph {
    std::vector<std::int64_t> neighbour;  // the other face of a two-face edge, or -1
    std::vector<char> same_direction;     // both faces run along the edge the same way
    std::vector<char> touches_rim;        // face f has a boundary or non-manifold edge
    std::vector<char> active;             // has area and is not a duplicate: takes part
    std::vector<std::int64_t> twin;       // the first face on the same corners, or -1
    std::vector<char> twin_same;          // ... listed in the same cyclic order
};

FaceGraph build_face_graph(const TriangleMesh& mesh, const std::vector<double>& area,
                           MeshOrientStats& stats) {
    const std::size_t n_faces = mesh.faces.size();
    const std::vector<std::uint32_t> id = weld_vertices(mesh.vertices);
    struct EdgeUse {
        std::uint32_t count = 0;
        std::size_t slot[2] = {0, 0};
        bool forward[2] = {false, false};
    };
    std::unordered_map<std::uint64_t, EdgeUse> edges;
    edges.reserve(2 * n_faces);
    struct CornersHash {
        std::size_t operator()(const std::array<std::uint32_t, 3>& c) const {
            return std::hash<std::uint64_t>()((static_cast<std::uint64_t>(c[0]) << 42) ^
                                              (static_cast<std::uint64_t>(c[1]) << 21) ^ c[2]);
        }
    };
    std::unordered_map<std::array<std::uint32_t, 3>, std::size_t, CornersHash> first_on;
    first_on.reserve(n_faces);
    FaceGraph graph;
    graph.active.assign(n_faces, 0);
    graph.twin.assign(n_faces, -1);
    graph.twin_same.assign(n_faces, 0);
    const auto edge_key = [&](std::size_t f, int k, bool& forward) {
        const std::uint32_t u = id[mesh.faces[f][k]];
        const std::uint32_t v = id[mesh.faces[f][(k + 1) % 3]];
        forward = u < v;
        return (static_cast<std::uint64_t>(std::min(u, v)) << 32) | std::max(u, v);
    };
    for (std::size_t f = 0; f < n_faces; ++f) {
        if (!(area[f] > 0.0)) {
            ++stats.degenerate_faces;
            continue;
        }
        // A face repeated on the same corners (scanned meshes have them) would make its edges
        // look non-manifold; it follows its first copy instead.
        const std::array<std::uint32_t, 3> corners = {id[mesh.faces[f][0]], id[mesh.faces[f][1]],
                                                      id[mesh.faces[f][2]]};
        std::array<std::uint32_t, 3> sorted = corners;
        std::sort(sorted.begin(), sorted.end());
        const auto [first, inserted] = first_on.emplace(sorted, f);
        if (!inserted) {
            ++stats.duplicate_faces;
            const auto& other = mesh.faces[first->second];
            const std::array<std::uint32_t, 3> twin = {id[other[0]], id[other[1]], id[other[2]]};
            graph.twin[f] = static_cast<std::int64_t>(first->second);
            // Same cyclic order: corners[0] sits in twin at some k and the next ones follow.
            const int k = twin[0] == corners[0] ? 0 : twin[1] == corners[0] ? 1 : 2;
            graph.twin_same[f] = twin[(k + 1) % 3] == corners[1];
            continue;
        }
        graph.active[f] = 1;
        for (int k = 0; k < 3; ++k) {
            bool forward = false;
            EdgeUse& use = edges[edge_key(f, k, forward)];
            if (use.count < 2) {
                use.slot[use.count] = 3 * f + static_cast<std::size_t>(k);
                use.forward[use.count] = forward;
            }
            ++use.count;
        }
    }
    graph.neighbour.assign(3 * n_faces, -1);
    graph.same_direction.assign(3 * n_faces, 0);
    graph.touches_rim.assign(n_faces, 0);
    for (const auto& [key, use] : edges) {
        if (use.count == 2) {
            for (int i = 0; i < 2; ++i) {
                graph.neighbour[use.slot[i]] = static_cast<std::int64_t>(use.slot[1 - i] / 3);
                graph.same_direction[use.slot[i]] = use.forward[0] == use.forward[1];
            }
            continue;
        }
        ++(use.count == 1 ? stats.boundary_edges : stats.non_manifold_edges);
    }
    for (std::size_t f = 0; f < n_faces; ++f) {
        if (!graph.active[f]) continue;
        for (int k = 0; k < 3; ++k) {
            if (graph.neighbour[3 * f + static_cast<std::size_t>(k)] < 0) graph.touches_rim[f] = 1;
        }
    }
    return graph;
}

struct Component {
    std::vector<std::size_t> faces;  // breadth-first order
    bool open = false;               // has a boundary or non-manifold edge
    bool conflicted = false;         // two neighbours could not agree
};

// Breadth-first over two-face edges, choosing each face's winding (+1 stored, -1 reversed) to
// run against its neighbour's along the shared edge, as in a consistently oriented surface.
std::vector<Component> consistent_components(const FaceGraph& graph,
                                             std::vector<signed char>& winding,
                                             MeshOrientStats& stats) {
    std::vector<Component> components;
    for (std::size_t seed = 0; seed < graph.active.size(); ++seed) {
        if (!graph.active[seed] || winding[seed] != 0) continue;
        Component part;
        winding[seed] = 1;
        part.faces.push_back(seed);
        for (std::size_t head = 0; head < part.faces.size(); ++head) {
            const std::size_t f = part.faces[head];
            part.open = part.open || graph.touches_rim[f];
            for (std::size_t k = 3 * f; k < 3 * f + 3; ++k) {
                const std::int64_t g = graph.neighbour[k];
                if (g < 0) continue;
                const auto gi = static_cast<std::size_t>(g);
                const auto wanted =
                    static_cast<signed char>(graph.same_direction[k] ? -winding[f] : winding[f]);
                if (winding[gi] == 0) {
                    winding[gi] = wanted;
                    part.faces.push_back(gi);
                } else if (winding[gi] != wanted && f < gi) {
                    ++stats.winding_conflicts;
                    part.conflicted = true;
                }
            }
        }
        components.push_back(std::move(part));
    }
    return components;
}

// Signed volume of a closed component with the chosen windings, relative to one of its vertices
// (a closed surface's volume does not depend on the origin; a near one keeps the digits).
double component_volume(const TriangleMesh& mesh, const std::vector<std::size_t>& faces,
                        const std::vector<signed char>& winding) {
    const Eigen::Vector3d origin = mesh.vertices[mesh.faces[faces.front()][0]];
    double six_volume = 0.0;
    for (const std::size_t f : faces) {
        const Eigen::Vector3d a = mesh.vertices[mesh.faces[f][0]] - origin;
        const Eigen::Vector3d b = mesh.vertices[mesh.faces[f][1]] - origin;
        const Eigen::Vector3d c = mesh.vertices[mesh.faces[f][2]] - origin;
        six_volume += winding[f] * a.dot(b.cross(c));
    }
    return six_volume / 6.0;
}

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

// Ray votes on which side of a face is inside, against the whole mesh in one Embree scene.
class FaceVoter {
  public:
    FaceVoter(const TriangleMesh& mesh, const std::vector<double>& area,
              const MeshOrientParams& params)
        : mesh_(mesh), params_(params) {
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        Eigen::Vector3d hi = -lo;
        for (const auto& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
        // Past Embree's single-precision rounding of the own face and past the overlapping,
        // nearly coincident patches of scanned meshes, yet far below any real wall thickness.
        const double extent =
            (hi - lo).norm() + std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
        epsilon_ = 1e-4 * extent;
        std::vector<std::array<std::uint32_t, 3>> faces;
        for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
            if (area[f] > 0.0) faces.push_back(mesh.faces[f]);
        }
        scene_.add_triangles(mesh.vertices, faces);
        scene_.commit();
    }

    // For each face: the rays' verdict that the side its normal (winding as chosen) points to is
    // inside (> 0), outside (< 0) or a tie (0).
    std::vector<int> vote(const std::vector<std::size_t>& faces,
                          const std::vector<signed char>& winding, int rays_per_side) const {
        std::vector<int> votes(faces.size(), 0);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, faces.size(), 16),
                          [&](const tbb::blocked_range<std::size_t>& range) {
                              for (std::size_t i = range.begin(); i != range.end(); ++i) {
                                  votes[i] = vote_one(faces[i], winding[faces[i]], rays_per_side);
                              }
                          });
        return votes;
    }

  private:
    int vote_one(std::size_t f, int winding, int rays_per_side) const {
        const auto& face = mesh_.faces[f];
        const Eigen::Vector3d& a = mesh_.vertices[face[0]];
        const Eigen::Vector3d& b = mesh_.vertices[face[1]];
        const Eigen::Vector3d& c = mesh_.vertices[face[2]];
        const Eigen::Vector3d centroid = (a + b + c) / 3.0;
        const Eigen::Vector3d n = winding * (b - a).cross(c - a).normalized();
        const Eigen::Vector3d u = n.unitOrthogonal();
        const Eigen::Vector3d v = n.cross(u);
        std::mt19937_64 rng(splitmix64(params_.seed ^ splitmix64(f)));
        int score = 0;
        for (const double side : {1.0, -1.0}) {
            for (int r = 0; r < rays_per_side; ++r) {
                // Cosine-distributed about side·n: few rays graze the face's own plane.
                const double radius = std::sqrt(uniform01(rng));
                const double phi = 2.0 * M_PI * uniform01(rng);
                const double height = std::sqrt(std::max(0.0, 1.0 - radius * radius));
                const Eigen::Vector3d direction =
                    radius * std::cos(phi) * u + radius * std::sin(phi) * v + side * height * n;
                const int crossings =
                    scene_.count_crossings(centroid, direction, epsilon_, epsilon_);
                // An odd count: this side is enclosed (inside); even (escaping too): outside.
                score += static_cast<int>(side) * (crossings % 2 == 1 ? 1 : -1);
            }
        }
        return score;
    }

    const TriangleMesh& mesh_;
    MeshOrientParams params_;
    RaycastScene scene_;
    double epsilon_ = 0.0;
};

}  // namespace

double TriangleMesh::signed_volume() const {
    double six_volume = 0.0;
    for (const auto& f : faces) {
        six_volume += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]]));
    }
    return six_volume / 6.0;
}

TriangleMesh load_mesh(const std::string& path, double scale) {
    if (!std::isfinite(scale) || !(scale > 0.0)) {
        throw InputError("scale", "= " + format_double(scale) +
                                      " must be a finite number > 0 (e.g. 0.001 for millimetres)");
    }
    const std::string ext = lower_extension(path);
    if (ext != ".ply" && ext != ".obj" && ext != ".stl") {
        throw InputError(path, "unknown mesh file extension " + quote_text(ext) +
                                   "; expected .ply, .obj or .stl");
    }
    const std::string data = read_whole_file(path);
    if (ext == ".ply") return load_ply(path, data, scale);
    if (ext == ".obj") return load_obj(path, data, scale);
    return load_stl(path, data, scale);
}

std::uint64_t ply_face_count(const std::string& path) {
    constexpr std::size_t kMaxHeader = std::size_t{1} << 20;
    check_mesh_file(path, "a PLY file");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    // Read until the end_header line is complete (binary data may follow it).
    std::string header;
    char chunk[4096];
    const auto complete = [&header]() {
        const std::size_t at = header.find("end_header");
        return at != std::string::npos && header.find('\n', at) != std::string::npos;
    };
    while (header.size() < kMaxHeader && !complete()) {
        in.read(chunk, sizeof(chunk));
        if (in.gcount() == 0) break;
        header.append(chunk, static_cast<std::size_t>(in.gcount()));
    }

    LineReader lines(header);
    std::string_view line;
    std::vector<std::string_view> tokens;
    if (!lines.next(line) || line != "ply") {
        throw InputError(
            path, "line 1: expected 'ply', found " + quote_text(line) + "; this is not a PLY file");
    }
    std::uint64_t faces = 0;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty()) continue;
        if (tokens[0] == "end_header") return faces;
        if (tokens[0] == "element" && tokens.size() >= 2 && tokens[1] == "face") {
            std::int64_t count = 0;
            if (tokens.size() != 3 || !parse_int(tokens[2], count) || count < 0) {
                throw InputError(path, "line " + std::to_string(lines.number()) +
                                           ": expected 'element face <count >= 0>', found " +
                                           quote_text(line));
            }
            faces = static_cast<std::uint64_t>(count);
        }
    }
    throw InputError(path, "the PLY header has no end_header line (read " +
                               std::to_string(header.size()) + " bytes)");
}

void MeshOrientParams::validate() const {
    if (rays_per_side < 1) {
        throw InputError("rays_per_side", "= " + std::to_string(rays_per_side) + " must be >= 1");
    }
    if (max_voting_faces < 1) {
        throw InputError("max_voting_faces",
                         "= " + std::to_string(max_voting_faces) + " must be >= 1");
    }
}

OrientedMesh orient_faces_outward(const TriangleMesh& mesh, const MeshOrientParams& params) {
    constexpr std::size_t kMinComponentRays = 256;
    params.validate();
    const std::vector<double> area = face_areas(mesh);
    const std::size_t n_faces = mesh.faces.size();
    OrientedMesh out;
    MeshOrientStats& stats = out.stats;
    out.mesh = mesh;

    const FaceGraph graph = build_face_graph(mesh, area, stats);
    // Relative to the stored winding: +1 keep, -1 reverse; 0 for faces that take no part.
    std::vector<signed char> winding(n_faces, 0);
    std::vector<Component> components = consistent_components(graph, winding, stats);
    stats.components = components.size();

    std::vector<signed char> outward(winding);
    std::unique_ptr<FaceVoter> voter;
    for (const Component& part : components) {
        if (!part.open && !part.conflicted) {
            ++stats.closed_components;
            const double volume = component_volume(mesh, part.faces, winding);
            if (volume == 0.0) {
                stats.unresolved_faces += part.faces.size();
                continue;
            }
            if (volume < 0.0) {
                for (const std::size_t f : part.faces)
                    outward[f] = static_cast<signed char>(-winding[f]);
            }
            continue;
        }
        ++stats.open_components;
        if (!voter) voter = std::make_unique<FaceVoter>(mesh, area, params);
        if (!part.conflicted) {
            // One bit for the whole component: an evenly spread subset of faces votes.
            const std::size_t n = part.faces.size();
            const std::size_t voters =
                std::min<std::size_t>(n, static_cast<std::size_t>(params.max_voting_faces));
            std::vector<std::size_t> chosen(voters);
            for (std::size_t i = 0; i < voters; ++i) chosen[i] = part.faces[i * n / voters];
            // A small component casts more rays per face, so that a few unlucky rays cannot
            // decide it.
            const int rays =
                std::max(params.rays_per_side,
                         static_cast<int>((kMinComponentRays + 2 * voters - 1) / (2 * voters)));
            const std::vector<int> votes = voter->vote(chosen, winding, rays);
            double balance = 0.0;
            for (std::size_t i = 0; i < voters; ++i) {
                if (votes[i] == 0) ++stats.undecided_faces;
                balance += area[chosen[i]] * (votes[i] > 0 ? 1.0 : votes[i] < 0 ? -1.0 : 0.0);
            }
            stats.voted_faces += voters;
            if (balance == 0.0) {
                stats.unresolved_faces += n;
            } else if (balance > 0.0) {  // the current winding's normals point inside
                for (const std::size_t f : part.faces)
                    outward[f] = static_cast<signed char>(-winding[f]);
            }
            continue;
        }
        // Non-orientable or inconsistent: every face follows its own vote; ties are resolved
        // from decided neighbours, breadth first.
        const std::vector<int> votes = voter->vote(part.faces, winding, params.rays_per_side);
        stats.voted_faces += part.faces.size();
        std::vector<std::size_t> queue;
        for (std::size_t i = 0; i < part.faces.size(); ++i) {
            const std::size_t f = part.faces[i];
            if (votes[i] == 0) {
                ++stats.undecided_faces;
                outward[f] = 0;
            } else {
                outward[f] = static_cast<signed char>(votes[i] > 0 ? -winding[f] : winding[f]);
                queue.push_back(f);
            }
        }
        for (std::size_t head = 0; head < queue.size(); ++head) {
            const std::size_t f = queue[head];
            for (int k = 0; k < 3; ++k) {
                const std::int64_t g = graph.neighbour[3 * f + k];
                if (g < 0 || outward[static_cast<std::size_t>(g)] != 0) continue;
                outward[static_cast<std::size_t>(g)] = static_cast<signed char>(
                    graph.same_direction[3 * f + k] ? -outward[f] : outward[f]);
                queue.push_back(static_cast<std::size_t>(g));
            }
        }
        for (const std::size_t f : part.faces) {
            if (outward[f] == 0) {
                ++stats.unresolved_faces;
                outward[f] = winding[f];
            }
        }
    }
    for (std::size_t f = 0; f < n_faces; ++f) {
        const std::int64_t twin = graph.twin[f];
        if (twin >= 0) {
            const signed char first = outward[static_cast<std::size_t>(twin)];
            outward[f] = static_cast<signed char>(graph.twin_same[f] ? first : -first);
        }
        if (outward[f] < 0) {
            std::swap(out.mesh.faces[f][1], out.mesh.faces[f][2]);
            ++stats.flipped_faces;
        }
    }
    return out;
}

MeshSample sample_mesh(const TriangleMesh& mesh, const MeshSampleParams& params,
                       const MeshOrientParams& orient) {
    if (params.count < 1) {
        throw InputError("count", "= " + std::to_string(params.count) + " must be >= 1");
    }
    orient.validate();
    const std::vector<double> area = face_areas(mesh);
    MeshSample result;
    std::vector<double> cumulative;
    cumulative.reserve(area.size());
    double total = 0.0;
    std::size_t last_positive = 0;
    for (std::size_t f = 0; f < area.size(); ++f) {
        if (area[f] > 0.0) {
            last_positive = f;
        } else {
            ++result.dropped_faces;
        }
        total += area[f];
        cumulative.push_back(total);
    }
    if (!(total > 0.0)) {
        result.orientation.degenerate_faces = result.dropped_faces;
        return result;
    }
    const OrientedMesh oriented = orient_faces_outward(mesh, orient);
    result.orientation = oriented.stats;

    std::mt19937_64 rng(params.seed);
    SurfacePoints& out = result.points;
    out.positions.reserve(static_cast<std::size_t>(params.count));
    out.normals.reserve(static_cast<std::size_t>(params.count));
    for (int i = 0; i < params.count; ++i) {
        // upper_bound skips zero-area faces: their cumulative value equals the previous one.
        const double target = uniform01(rng) * total;
        std::size_t f = static_cast<std::size_t>(
            std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin());
        // Rounding of target can reach total; the last face with area is then the right one.
        f = std::min(f, last_positive);
        const auto& face = mesh.faces[f];
        const Eigen::Vector3d& a = mesh.vertices[face[0]];
        const Eigen::Vector3d& b = mesh.vertices[face[1]];
        const Eigen::Vector3d& c = mesh.vertices[face[2]];
        // sqrt makes the barycentric point uniform over the triangle's area.
        const double s = std::sqrt(uniform01(rng));
        const double t = uniform01(rng);
        // Offsets from a keep points exactly on axis-aligned faces (zero differences).
        out.positions.push_back(a + (s * (1.0 - t)) * (b - a) + (s * t) * (c - a));
        const double side = oriented.mesh.faces[f] == face ? -1.0 : 1.0;
        out.normals.push_back(side * (b - a).cross(c - a).normalized());
    }
    return result;
}

SurfacePoints sample_mesh_surface(const TriangleMesh& mesh, const MeshSampleParams& params) {
    return sample_mesh(mesh, params).points;
}

}  // namespace fcgrasp
