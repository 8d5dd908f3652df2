#include "io/scan_file.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>

#include "grasp/error.hpp"
#include "io/pcd_header.hpp"
#include "io/ply.hpp"
#include "io/quiet_pcl.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

// A PLY header is a few hundred bytes; the cap stops a binary file without newlines from being
// read whole as "header".
constexpr std::size_t kMaxHeaderBytes = 1 << 20;

std::string join(const std::vector<std::string>& names) {
    std::string out;
    for (const auto& name : names) out += (out.empty() ? "" : " ") + name;
    return out.empty() ? "(none)" : out;
}

std::size_t index_of(const std::vector<std::string>& names, const std::string& name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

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

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The requested x y z (and nx ny nz) of the vertex rows.
class ScanRows : public PlyRowSink {
  public:
    ScanRows(ScanFile& scan, std::size_t vertex, std::array<bool, 6> single, bool normals)
        : scan_(scan), vertex_(vertex), single_(single), normals_(normals) {}
    void begin_element(std::size_t element, std::uint64_t rows_bound) override {
        if (element != vertex_) return;
        scan_.positions.reserve(rows_bound);
        if (normals_) scan_.normals.reserve(rows_bound);
    }
    void end_row(std::size_t element, const std::vector<double>& values,
                 std::size_t /*line*/) override {
        if (element != vertex_) return;
        std::array<double, 6> v{};
        for (std::size_t k = 0; k < values.size(); ++k) v[k] = as_declared(values[k], single_[k]);
        scan_.positions.emplace_back(v[0], v[1], v[2]);
        if (normals_) scan_.normals.emplace_back(v[3], v[4], v[5]);
    }

  private:
    // A declared float holds the float32 nearest to an ascii text, as a binary file holds.
    static double as_declared(double value, bool single) {
        if (!single) return value;
        if (std::abs(value) > std::numeric_limits<float>::max()) {
            return std::copysign(std::numeric_limits<double>::infinity(), value);
        }
        return static_cast<double>(static_cast<float>(value));
    }

    ScanFile& scan_;
    std::size_t vertex_;
    std::array<bool, 6> single_;
    bool normals_;
};

}  // namespace

ScanFile read_pcd_scan(const std::string& path, std::uint64_t file_size) {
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
    ScanFile raw;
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

ScanFile read_ply_scan(const std::string& path) {
    const std::string text = read_file(path);
    const PlyHeader header = parse_ply_header(path, text);
    const std::vector<PlyElement>& elements = header.elements;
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
    std::vector<PlyElementRequest> requests(vertex_index + 1);
    std::vector<std::size_t>& wanted = requests[vertex_index].scalars;
    wanted.assign(picks.position.begin(), picks.position.end());
    if (picks.normal) wanted.insert(wanted.end(), picks.normal->begin(), picks.normal->end());
    std::array<bool, 6> single{};
    for (std::size_t k = 0; k < wanted.size(); ++k) {
        const PlyProperty& property = vertex.properties[wanted[k]];
        if (property.is_list) {
            throw InputError(path, "vertex property " + property.name +
                                       " is a list; coordinates and normals must be scalars");
        }
        single[k] = property.value_type == PlyType::kFloat32;
    }
    if (vertex.count == 0) throw InputError(path, "has 0 vertices; a scan needs at least one");
    if (vertex.count > 0xffffffffULL) {
        throw InputError(path, "has " + std::to_string(vertex.count) +
                                   " vertices; at most 2^32 - 1 are supported");
    }

    ScanFile raw;
    raw.width = static_cast<std::uint32_t>(vertex.count);
    ScanRows rows(raw, vertex_index, single, picks.normal.has_value());
    try {
        read_ply_data(path, header, text, requests, vertex_index + 1, rows);
    } catch (const PlyTruncatedError& e) {
        // The scan loader's own wording, which its users and tests know.
        throw InputError(path, "truncated: the binary data ends in " + e.element() + " " +
                                   std::to_string(e.row()));
    }
    return raw;
}

ScanHeader read_scan_header(const std::string& path) {
    ScanHeader out;
    const std::string ext = text::lower_extension(path);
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

}  // namespace fcgrasp
