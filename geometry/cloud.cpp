#include "geometry/cloud.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "geometry/number_text.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

template <class T>
void compact(std::vector<T>& v, const std::vector<std::uint32_t>& keep) {
    if (v.empty()) return;
    for (std::size_t j = 0; j < keep.size(); ++j) v[j] = v[keep[j]];
    v.resize(keep.size());
}

template <class T>
std::vector<T> gather(const std::vector<T>& v, const std::vector<std::uint32_t>& indices) {
    std::vector<T> out;
    if (v.empty()) return out;
    out.resize(indices.size());
    for (std::size_t j = 0; j < indices.size(); ++j) out[j] = v[indices[j]];
    return out;
}

}  // namespace

void Intrinsics::validate() const {
    const std::pair<const char*, double> focal[] = {{"fx", fx}, {"fy", fy}};
    for (const auto& [name, value] : focal) {
        if (!std::isfinite(value) || value <= 0.0) {
            throw InputError(std::string("intrinsics.") + name,
                             "= " + number_text(value) + " must be finite and > 0 (pixels)");
        }
    }
    const std::pair<const char*, double> centre[] = {{"cx", cx}, {"cy", cy}};
    for (const auto& [name, value] : centre) {
        if (!std::isfinite(value)) {
            throw InputError(std::string("intrinsics.") + name,
                             "= " + number_text(value) + " must be finite (pixels)");
        }
    }
}

std::optional<Eigen::Vector2d> Sensor::project(const Eigen::Vector3d& p) const {
    if (!intrinsics) return std::nullopt;
    const Eigen::Vector3d c = T_world_sensor.inverse() * p;
    if (!(c.z() > 0.0)) return std::nullopt;
    return Eigen::Vector2d(intrinsics->fx * c.x() / c.z() + intrinsics->cx,
                           intrinsics->fy * c.y() / c.z() + intrinsics->cy);
}

Eigen::Vector3d Sensor::back_project(double u, double v, double z_m) const {
    const Intrinsics& k = *intrinsics;
    return T_world_sensor * Eigen::Vector3d((u - k.cx) / k.fx * z_m, (v - k.cy) / k.fy * z_m, z_m);
}

bool Cloud::has_sensor_axes() const {
    return !sensors.empty() &&
           std::all_of(sensors.begin(), sensors.end(), [](const Sensor& s) { return s.has_axis; });
}

const std::vector<float>* Cloud::field(const std::string& name) const {
    for (const PointField& f : fields)
        if (f.name == name) return &f.values;
    return nullptr;
}

std::vector<float>* Cloud::field(const std::string& name) {
    for (PointField& f : fields)
        if (f.name == name) return &f.values;
    return nullptr;
}

std::vector<float>& Cloud::add_field(const std::string& name, float initial) {
    if (std::vector<float>* existing = field(name)) return *existing;
    fields.push_back({name, std::vector<float>(size(), initial)});
    return fields.back().values;
}

void Cloud::keep(const std::vector<std::uint32_t>& kept) {
    for (std::size_t j = 0; j < kept.size(); ++j) {
        if (kept[j] >= size() || (j > 0 && kept[j] <= kept[j - 1]))
            throw std::invalid_argument("Cloud::keep: indices must be ascending and in range");
    }
    if (kept.size() == size()) return;
    // Ascending indices: slot j is written after it was read (kept[j] >= j), so the compaction
    // needs no second buffer.
    compact(positions, kept);
    compact(normals, kept);
    compact(sensor_ids, kept);
    for (PointField& f : fields) compact(f.values, kept);
}

Cloud Cloud::subset(const std::vector<std::uint32_t>& indices) const {
    Cloud out;
    out.positions = gather(positions, indices);
    out.normals = gather(normals, indices);
    out.normals_inward = normals_inward;
    out.sensors = sensors;
    out.sensor_ids = gather(sensor_ids, indices);
    for (const PointField& f : fields) out.fields.push_back({f.name, gather(f.values, indices)});
    return out;
}

void Cloud::append(const Cloud& other) {
    if (empty() && sensors.empty()) {
        *this = other;
        return;
    }
    // A side without points constrains nothing, but its sensors still get their ids (so sensor
    // i of a fusion is input i). Sensors stay known only when both sides know theirs.
    const bool known = (has_sensors() || empty()) && (other.has_sensors() || other.empty());
    if (known) {
        if (sensors.size() + other.sensors.size() > 65535)
            throw std::length_error("Cloud::append: more than 65535 sensors");
        const std::size_t base = sensors.size();
        if (sensor_ids.empty() && base + other.sensors.size() > 1) sensor_ids.assign(size(), 0);
        if (base + other.sensors.size() > 1) {
            sensor_ids.reserve(size() + other.size());
            for (std::size_t i = 0; i < other.size(); ++i) {
                const std::size_t id = other.sensor_ids.empty() ? 0 : other.sensor_ids[i];
                sensor_ids.push_back(static_cast<std::uint16_t>(base + id));
            }
        }
        sensors.insert(sensors.end(), other.sensors.begin(), other.sensors.end());
    } else {
        sensors.clear();
        sensor_ids.clear();
    }
    const bool with_normals = (has_normals() || empty()) && (other.has_normals() || other.empty());
    if (with_normals) {
        normals.insert(normals.end(), other.normals.begin(), other.normals.end());
        normals_inward = (empty() || normals_inward) && (other.empty() || other.normals_inward);
    } else {
        normals.clear();
        normals_inward = false;
    }
    if (empty()) {
        fields = other.fields;
    } else if (!other.empty()) {
        std::vector<PointField> merged;
        for (PointField& f : fields) {
            if (const std::vector<float>* o = other.field(f.name)) {
                f.values.insert(f.values.end(), o->begin(), o->end());
                merged.push_back(std::move(f));
            }
        }
        fields = std::move(merged);
    }
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
}

StageOutput StageOutput::selection(std::vector<std::uint32_t> kept) {
    StageOutput out;
    out.keep = std::move(kept);
    return out;
}

StageOutput StageOutput::new_cloud(Cloud cloud) {
    StageOutput out;
    out.cloud = std::move(cloud);
    return out;
}

StageOutput StageOutput::new_normals(std::vector<Eigen::Vector3f> normals, bool inward) {
    StageOutput out;
    out.normals = std::move(normals);
    out.normals_inward = inward;
    return out;
}

void apply_stage_output(Cloud& cloud, StageOutput&& out) {
    if (out.cloud) {
        cloud = std::move(*out.cloud);
    } else if (out.keep) {
        cloud.keep(*out.keep);
    }
    if (out.normals) {
        if (out.normals->size() != cloud.size())
            throw std::invalid_argument("apply_stage_output: normals do not match the points");
        cloud.normals = std::move(*out.normals);
        cloud.normals_inward = out.normals_inward;
    }
    for (PointField& f : out.fields) {
        if (f.values.size() != cloud.size())
            throw std::invalid_argument("apply_stage_output: field " + f.name +
                                        " does not match the points");
        if (std::vector<float>* existing = cloud.field(f.name)) {
            *existing = std::move(f.values);
        } else {
            cloud.fields.push_back(std::move(f));
        }
    }
}

std::vector<Eigen::Vector3d> to_double(const std::vector<Eigen::Vector3f>& v) {
    std::vector<Eigen::Vector3d> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i].cast<double>();
    return out;
}

std::vector<Eigen::Vector3f> to_float(const std::vector<Eigen::Vector3d>& v) {
    std::vector<Eigen::Vector3f> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i].cast<float>();
    return out;
}

}  // namespace fcgrasp
