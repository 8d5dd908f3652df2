#include "geometry/raycast_scene.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <mutex>

#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

constexpr const char* kSubject = "raycast_scene";

const char* error_name(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE:
            return "RTC_ERROR_NONE";
        case RTC_ERROR_UNKNOWN:
            return "RTC_ERROR_UNKNOWN";
        case RTC_ERROR_INVALID_ARGUMENT:
            return "RTC_ERROR_INVALID_ARGUMENT";
        case RTC_ERROR_INVALID_OPERATION:
            return "RTC_ERROR_INVALID_OPERATION";
        case RTC_ERROR_OUT_OF_MEMORY:
            return "RTC_ERROR_OUT_OF_MEMORY";
        case RTC_ERROR_UNSUPPORTED_CPU:
            return "RTC_ERROR_UNSUPPORTED_CPU";
        case RTC_ERROR_CANCELLED:
            return "RTC_ERROR_CANCELLED";
    }
    return "RTC_ERROR_?";
}

// Embree works in single precision; a double that overflows a float would become inf there.
bool fits_float(const Eigen::Vector3f& v) { return v.allFinite(); }

bool fits_float(const Eigen::Vector3d& v) {
    constexpr double kMax = static_cast<double>(std::numeric_limits<float>::max());
    return v.allFinite() && v.cwiseAbs().maxCoeff() < kMax;
}

}  // namespace

/// Per-primitive unit normals of one attached geometry (face normals or disc normals).
struct RaycastScene::Geometry {
    std::vector<Eigen::Vector3d> normals;
};

/// What Embree's error callback saw: the first error since the last check.
struct RaycastScene::ErrorLog {
    std::mutex mutex;
    RTCError code = RTC_ERROR_NONE;
    std::string message;

    static void record(void* user, RTCError code, const char* text) {
        auto* log = static_cast<ErrorLog*>(user);
        std::lock_guard<std::mutex> lock(log->mutex);
        if (log->code == RTC_ERROR_NONE) {
            log->code = code;
            log->message = text != nullptr ? text : "";
        }
    }
};

RaycastScene::RaycastScene(const std::string& device_config) : errors_(new ErrorLog) {
    device_ = rtcNewDevice(device_config.empty() ? nullptr : device_config.c_str());
    if (device_ == nullptr) {
        const RTCError code = rtcGetDeviceError(nullptr);
        throw InputError(kSubject, std::string("Embree could not create a device with config \"") +
                                       device_config + "\" (" + error_name(code) + ")");
    }
    rtcSetDeviceErrorFunction(device_, &ErrorLog::record, errors_.get());
    scene_ = rtcNewScene(device_);
    if (scene_ != nullptr) rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    try {
        throw_if_error("creating the scene");
    } catch (...) {
        if (scene_ != nullptr) rtcReleaseScene(scene_);
        rtcReleaseDevice(device_);
        throw;
    }
}

RaycastScene::~RaycastScene() {
    if (scene_ != nullptr) rtcReleaseScene(scene_);
    if (device_ != nullptr) rtcReleaseDevice(device_);
}

void RaycastScene::throw_if_error(const std::string& when) {
    std::lock_guard<std::mutex> lock(errors_->mutex);
    if (errors_->code == RTC_ERROR_NONE) return;
    const std::string text = std::string("Embree reported ") + error_name(errors_->code) +
                             " while " + when +
                             (errors_->message.empty() ? "" : ": " + errors_->message);
    errors_->code = RTC_ERROR_NONE;
    errors_->message.clear();
    throw InputError(kSubject, text);
}

std::uint32_t RaycastScene::add_triangles(const std::vector<Eigen::Vector3d>& vertices,
                                          const std::vector<std::array<std::uint32_t, 3>>& faces) {
    if (faces.empty()) throw InputError(kSubject, "add_triangles: the mesh has no faces");
    for (std::size_t i = 0; i < vertices.size(); ++i) {
        if (!fits_float(vertices[i])) {
            throw InputError(kSubject, "add_triangles: vertex " + std::to_string(i) +
                                           " is not finite (or exceeds float range)");
        }
    }
    Geometry record;
    record.normals.reserve(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) {
        for (const std::uint32_t index : faces[f]) {
            if (index >= vertices.size()) {
                throw InputError(kSubject, "add_triangles: face " + std::to_string(f) +
                                               " indexes vertex " + std::to_string(index) + " of " +
                                               std::to_string(vertices.size()));
            }
        }
        const Eigen::Vector3d& a = vertices[faces[f][0]];
        const Eigen::Vector3d n = (vertices[faces[f][1]] - a).cross(vertices[faces[f][2]] - a);
        const double norm = n.norm();
        record.normals.push_back(norm > 0.0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::Zero());
    }

    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertex_buffer = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), vertices.size()));
    auto* index_buffer = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), faces.size()));
    if (vertex_buffer != nullptr && index_buffer != nullptr) {
        for (std::size_t i = 0; i < vertices.size(); ++i) {
            for (int k = 0; k < 3; ++k)
                vertex_buffer[3 * i + k] = static_cast<float>(vertices[i][k]);
        }
        for (std::size_t f = 0; f < faces.size(); ++f) {
            for (int k = 0; k < 3; ++k) index_buffer[3 * f + k] = faces[f][k];
        }
    }
    rtcCommitGeometry(geometry);
    const unsigned id = rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    throw_if_error("adding triangles");
    committed_ = false;
    geometries_.resize(std::max<std::size_t>(geometries_.size(), id + 1));
    geometries_[id] = std::move(record);
    return id;
}

std::uint32_t RaycastScene::add_discs(const std::vector<Eigen::Vector3f>& centers,
                                      const std::vector<Eigen::Vector3f>& normals,
                                      const std::vector<double>& radii) {
    if (centers.empty()) throw InputError(kSubject, "add_discs: no discs");
    if (normals.size() != centers.size() || radii.size() != centers.size()) {
        throw InputError(kSubject, "add_discs: " + std::to_string(centers.size()) + " centres, " +
                                       std::to_string(normals.size()) + " normals and " +
                                       std::to_string(radii.size()) +
                                       " radii; the sizes must be equal");
    }
    Geometry record;
    record.normals.reserve(centers.size());
    for (std::size_t i = 0; i < centers.size(); ++i) {
        const double norm = normals[i].norm();
        if (!fits_float(centers[i]) || !fits_float(normals[i]) || !(norm > 0.0)) {
            throw InputError(kSubject, "add_discs: disc " + std::to_string(i) +
                                           " has a non-finite centre or a zero/non-finite normal");
        }
        if (!(radii[i] > 0.0) || !std::isfinite(radii[i])) {
            throw InputError(kSubject, "add_discs: radius of disc " + std::to_string(i) + " = " +
                                           std::to_string(radii[i]) + " must be finite and > 0");
        }
        record.normals.push_back((normals[i] / static_cast<float>(norm)).cast<double>());
    }

    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT);
    auto* vertex_buffer = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), centers.size()));
    auto* normal_buffer = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_NORMAL, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), centers.size()));
    if (vertex_buffer != nullptr && normal_buffer != nullptr) {
        for (std::size_t i = 0; i < centers.size(); ++i) {
            for (int k = 0; k < 3; ++k) {
                vertex_buffer[4 * i + k] = static_cast<float>(centers[i][k]);
                normal_buffer[3 * i + k] = static_cast<float>(record.normals[i][k]);
            }
            vertex_buffer[4 * i + 3] = static_cast<float>(radii[i]);
        }
    }
    rtcCommitGeometry(geometry);
    const unsigned id = rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    throw_if_error("adding discs");
    committed_ = false;
    geometries_.resize(std::max<std::size_t>(geometries_.size(), id + 1));
    geometries_[id] = std::move(record);
    return id;
}

std::uint32_t RaycastScene::add_spheres(const std::vector<Eigen::Vector3f>& centers,
                                        double radius) {
    if (centers.empty()) throw InputError(kSubject, "add_spheres: no spheres");
    if (!(radius > 0.0) || !std::isfinite(radius))
        throw InputError(kSubject, "add_spheres: radius = " + std::to_string(radius) +
                                       " must be finite and > 0");
    for (std::size_t i = 0; i < centers.size(); ++i)
        if (!fits_float(centers[i]))
            throw InputError(
                kSubject, "add_spheres: sphere " + std::to_string(i) + " has a non-finite centre");
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* vertex_buffer = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), centers.size()));
    if (vertex_buffer != nullptr) {
        for (std::size_t i = 0; i < centers.size(); ++i) {
            for (int k = 0; k < 3; ++k)
                vertex_buffer[4 * i + k] = static_cast<float>(centers[i][k]);
            vertex_buffer[4 * i + 3] = static_cast<float>(radius);
        }
    }
    rtcCommitGeometry(geometry);
    const unsigned id = rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    throw_if_error("adding spheres");
    committed_ = false;
    geometries_.resize(std::max<std::size_t>(geometries_.size(), id + 1));
    geometries_[id] = Geometry{};
    return id;
}

void RaycastScene::commit() {
    rtcCommitScene(scene_);
    throw_if_error("committing the scene");
    committed_ = true;
}

void RaycastScene::check_ray(const Ray& ray) const {
    if (!committed_) throw InputError(kSubject, "cast before commit(): commit the scene first");
    if (!fits_float(ray.origin)) throw InputError(kSubject, "ray origin is not finite");
    if (!fits_float(ray.direction) || !(ray.direction.squaredNorm() > 0.0)) {
        throw InputError(kSubject, "ray direction must be finite and non-zero");
    }
    if (!(ray.t_near >= 0.0) || std::isinf(ray.t_near) || std::isnan(ray.t_far) ||
        ray.t_far < ray.t_near) {
        throw InputError(kSubject, "ray interval [" + std::to_string(ray.t_near) + ", " +
                                       std::to_string(ray.t_far) +
                                       "] must satisfy 0 <= t_near <= t_far");
    }
}

RayHit RaycastScene::intersect(const Ray& ray) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit query;
    query.ray.org_x = static_cast<float>(ray.origin.x());
    query.ray.org_y = static_cast<float>(ray.origin.y());
    query.ray.org_z = static_cast<float>(ray.origin.z());
    query.ray.tnear = static_cast<float>(ray.t_near);
    query.ray.dir_x = static_cast<float>(ray.direction.x());
    query.ray.dir_y = static_cast<float>(ray.direction.y());
    query.ray.dir_z = static_cast<float>(ray.direction.z());
    query.ray.time = 0.0f;
    query.ray.tfar = std::isinf(ray.t_far) ? std::numeric_limits<float>::infinity()
                                           : static_cast<float>(ray.t_far);
    query.ray.mask = 0xFFFFFFFFu;
    query.ray.id = 0;
    query.ray.flags = 0;
    query.hit.Ng_x = 0.0f;
    query.hit.Ng_y = 0.0f;
    query.hit.Ng_z = 0.0f;
    query.hit.u = 0.0f;
    query.hit.v = 0.0f;
    query.hit.primID = RTC_INVALID_GEOMETRY_ID;
    query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &query);

    RayHit result;
    if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return result;
    result.t = static_cast<double>(query.ray.tfar);
    result.geometry_id = query.hit.geomID;
    result.primitive_id = query.hit.primID;
    const Geometry& g = geometries_[result.geometry_id];
    if (g.normals.empty()) {  // spheres: Embree's geometric normal
        result.normal = Eigen::Vector3d(query.hit.Ng_x, query.hit.Ng_y, query.hit.Ng_z);
        if (result.normal.squaredNorm() > 0.0) result.normal.normalize();
    } else {
        result.normal = g.normals[result.primitive_id];
    }
    return result;
}

RayHit RaycastScene::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                          double t_near, double t_far) const {
    const Ray ray{origin, direction, t_near, t_far};
    check_ray(ray);
    return intersect(ray);
}

std::vector<RayHit> RaycastScene::cast_many(const std::vector<Ray>& rays) const {
    for (const Ray& ray : rays) check_ray(ray);
    std::vector<RayHit> hits(rays.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), 256),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                          for (std::size_t i = range.begin(); i != range.end(); ++i) {
                              hits[i] = intersect(rays[i]);
                          }
                      });
    return hits;
}

std::vector<RayHit> RaycastScene::cast_all(const Eigen::Vector3d& origin,
                                           const Eigen::Vector3d& direction, double t_near,
                                           double t_far, std::size_t max_hits) const {
    Ray ray{origin, direction, t_near, t_far};
    check_ray(ray);
    std::vector<RayHit> hits;
    while (hits.size() < max_hits) {
        const RayHit hit = intersect(ray);
        if (!hit.hit()) break;
        hits.push_back(hit);
        // Stepping a relative 1e-6 past the hit clears Embree's single precision t.
        ray.t_near = hit.t + std::max(1e-6 * std::abs(hit.t), 1e-9);
        if (ray.t_near > ray.t_far) break;
    }
    return hits;
}

int RaycastScene::count_crossings(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double t_near, double merge_distance) const {
    int crossings = 0;
    double last_t = -std::numeric_limits<double>::infinity();
    for (const RayHit& hit : cast_all(origin, direction, t_near)) {
        if (hit.t - last_t > merge_distance) ++crossings;
        last_t = hit.t;
    }
    return crossings;
}

}  // namespace fcgrasp
