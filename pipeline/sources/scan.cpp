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
        if (organised) scan.pixels.push_back(static_cast<std::uint32_t>(i));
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

bool fit_organised_camera(Scan& scan, DepthImage* image, double max_rms_px) {
    Cloud& cloud = scan.cloud;
    if (scan.height < 2 || cloud.sensors.size() != 1 || scan.pixels.size() != cloud.size() ||
        cloud.size() < 100)
        return false;
    Sensor& sensor = cloud.sensors.front();
    const Eigen::Isometry3d T_sensor_world = sensor.T_world_sensor.inverse();
    // Normal equations of u = fx·a + cx (a = x/z) and v = fy·b + cy (b = y/z).
    Eigen::Matrix2d Au = Eigen::Matrix2d::Zero(), Av = Eigen::Matrix2d::Zero();
    Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Eigen::Vector3d c = T_sensor_world * cloud.positions[i].cast<double>();
        if (!(c.z() > 0.0)) return false;
        const double u = scan.pixels[i] % scan.width, v = scan.pixels[i] / scan.width;
        const Eigen::Vector2d a(c.x() / c.z(), 1.0), b(c.y() / c.z(), 1.0);
        Au += a * a.transpose();
        bu += a * u;
        Av += b * b.transpose();
        bv += b * v;
    }
    if (std::abs(Au.determinant()) < 1e-12 || std::abs(Av.determinant()) < 1e-12) return false;
    const Eigen::Vector2d ku = Au.ldlt().solve(bu), kv = Av.ldlt().solve(bv);
    Intrinsics k;
    k.fx = ku[0];
    k.cx = ku[1];
    k.fy = kv[0];
    k.cy = kv[1];
    if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
        return false;
    double su = 0.0, sv = 0.0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
        const Eigen::Vector3d c = T_sensor_world * cloud.positions[i].cast<double>();
        const double u = scan.pixels[i] % scan.width, v = scan.pixels[i] / scan.width;
        su += std::pow(k.fx * c.x() / c.z() + k.cx - u, 2);
        sv += std::pow(k.fy * c.y() / c.z() + k.cy - v, 2);
    }
    const double n = static_cast<double>(cloud.size());
    if (!(std::sqrt(su / n) < max_rms_px && std::sqrt(sv / n) < max_rms_px)) return false;
    sensor.intrinsics = k;
    sensor.has_axis = true;
    sensor.image_width = scan.width;
    sensor.image_height = scan.height;
    if (image) {
        image->sensor = 0;
        image->width = scan.width;
        image->height = scan.height;
        image->z_m.assign(static_cast<std::size_t>(scan.width) * scan.height, 0.0f);
        for (std::size_t i = 0; i < cloud.size(); ++i)
            image->z_m[scan.pixels[i]] =
                static_cast<float>((T_sensor_world * cloud.positions[i].cast<double>()).z());
    }
    return true;
}

}  // namespace fcgrasp
