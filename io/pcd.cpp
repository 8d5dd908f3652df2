#include "io/pcd.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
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

#include "geometry/cloud.hpp"
#include "grasp/error.hpp"
#include "io/atomic_file.hpp"
#include "io/pcd_header.hpp"
#include "io/quiet_pcl.hpp"

namespace fcgrasp {

namespace {

constexpr std::array<const char*, 6> kRequiredFields = {"x",        "y",        "z",
                                                        "normal_x", "normal_y", "normal_z"};
constexpr std::size_t kMinPoints = 4;
constexpr double kMinNormalLength = 1e-6;
// Metres; beyond this a file is in the wrong units or corrupt, and the search's grid arithmetic
// (cell indices from coordinates) would overflow.
constexpr double kMaxAbsCoordinate = 1e6;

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

// The fields `fcgrasp grasp` reads must be float32 scalars, and there must be enough points.
void check_grasp_fields(const std::string& path, const PcdHeader& header) {
    std::vector<std::string> missing;
    for (const char* name : kRequiredFields) {
        const std::size_t found = header.find(name);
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
}

}  // namespace

std::vector<std::uint8_t> point_flags_from_fields(const std::vector<PointField>& fields,
                                                  std::size_t num_points, PlanParams& plan) {
    std::vector<std::uint8_t> flags;
    for (const PointField& f : fields) {
        const bool doubt =
            f.name == kOrientationConfidenceField && plan.hand.min_orientation_confidence > 0.0;
        const bool inferred = f.name == "observed";
        const bool edge = f.name == kSurfaceVariationField && plan.hand.max_surface_variation > 0.0;
        if ((!doubt && !inferred && !edge) || f.values.size() != num_points) continue;
        flags.resize(num_points, 0);
        if (edge)
            plan.hand.max_surface_variation = edge_limit(plan.hand.max_surface_variation, f.values);
        for (std::size_t i = 0; i < num_points; ++i) {
            if (doubt && f.values[i] < plan.hand.min_orientation_confidence)
                flags[i] |= kPointDoubtfulOrientation;
            if (inferred && f.values[i] < 0.5f) flags[i] |= kPointInferred;
            if (edge && f.values[i] > plan.hand.max_surface_variation) flags[i] |= kPointOnEdge;
        }
    }
    return flags;
}

SurfacePoints read_surface_points_pcd(const std::string& path, std::vector<PointField>* fields,
                                      std::vector<Eigen::Vector3f>* file_normals) {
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
    const PcdHeader header = parse_pcd_header(path, in);
    check_grasp_fields(path, header);
    // The per-point fields of points.pcd that the search uses.
    const std::array<const char*, 3> kept_fields = {kOrientationConfidenceField, "observed",
                                                    kObjectField};
    for (const char* name : kept_fields) {
        const std::size_t f = header.find(name);
        if (f < header.fields.size() &&
            (header.types[f] != 'F' || header.sizes[f] != 4 || header.counts[f] != 1)) {
            throw InputError(path, std::string("field ") + name +
                                       " must be one float32 (TYPE F, SIZE 4, COUNT 1)");
        }
    }
    check_pcd_data(path, header, in, file_size);
    in.close();

    pcl::PointCloud<pcl::PointNormal> cloud;
    pcl::PCLPointCloud2 blob;
    {
        QuietPcl quiet;
        pcl::PCDReader reader;
        Eigen::Vector4f origin;
        Eigen::Quaternionf orientation;
        int version = 0;
        int data_type = 0;
        unsigned int data_idx = 0;
        int result = -1;
        try {
            result =
                reader.readHeader(path, blob, origin, orientation, version, data_type, data_idx);
            if (result == 0) result = reader.read(path, blob);
            if (result == 0) pcl::fromPCLPointCloud2(blob, cloud);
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
        if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxAbsCoordinate) {
            throw InputError(path, which() + " has a coordinate " + vector_text(p.x, p.y, p.z) +
                                       " beyond 1e6 m; coordinates are metres (wrong units or a "
                                       "corrupt file?)");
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
        if (file_normals) file_normals->emplace_back(p.normal_x, p.normal_y, p.normal_z);
    }
    if (fields != nullptr) {
        fields->clear();
        for (const pcl::PCLPointField& f : blob.fields) {
            if (std::find_if(kept_fields.begin(), kept_fields.end(),
                             [&](const char* name) { return f.name == name; }) == kept_fields.end())
                continue;
            PointField out_field{f.name, std::vector<float>(cloud.size())};
            for (std::size_t i = 0; i < cloud.size(); ++i) {
                float c = 0.0f;
                std::memcpy(&c, &blob.data[i * blob.point_step + f.offset], sizeof(float));
                out_field.values[i] = std::isfinite(c) ? c : 0.0f;
            }
            fields->push_back(std::move(out_field));
        }
    }
    const Eigen::Vector3d& first = out.positions.front();
    if (std::all_of(out.positions.begin(), out.positions.end(),
                    [&](const Eigen::Vector3d& q) { return q == first; })) {
        throw InputError(
            path, "all " + std::to_string(out.positions.size()) +
                      " points are at the same position " +
                      vector_text(static_cast<float>(first.x()), static_cast<float>(first.y()),
                                  static_cast<float>(first.z())) +
                      "; the grasp search needs points spread over an object");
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

    // The bytes pcl::io::savePCDFileBinary writes (PCDWriter::writeBinary: PCL's header, then
    // each point's fields packed without padding), made in memory so that the file goes through
    // the one atomic writer.
    std::string bytes = pcl::PCDWriter::generateHeader(cloud) + "DATA binary\n";
    const std::vector<pcl::PCLPointField> fields = pcl::getFields<pcl::PointNormal>();
    for (const pcl::PointNormal& q : cloud)
        for (const pcl::PCLPointField& f : fields)
            if (f.name != "_")
                bytes.append(reinterpret_cast<const char*>(&q) + f.offset,
                             f.count * pcl::getFieldSize(f.datatype));
    write_file_atomically(path, bytes);
}

}  // namespace fcgrasp
