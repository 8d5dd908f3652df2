#include "pipeline/sources/scan.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"
#include "io/scan_file.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

constexpr double kMinNormalLength = 1e-6;

std::string vector_text(const Eigen::Vector3d& v) {
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "[%g, %g, %g]", v.x(), v.y(), v.z());
    return buffer;
}

}  // namespace

void ScanParams::validate() const {
    if (!std::isfinite(scale) || scale <= 0.0) {
        throw InputError("scale", "= " + number_text(scale) +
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
    const std::string ext = text::lower_extension(path);
    ScanFile raw;
    if (ext == ".pcd") {
        raw = read_pcd_scan(path, file_size);
    } else if (ext == ".ply") {
        raw = read_ply_scan(path);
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
