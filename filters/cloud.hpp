#pragma once
/// The data that flows between pipeline stages.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace fcgrasp {

/// A plane n·x + d = 0 (n unit) with the points that were found on it, world frame, metres.
struct Plane {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
    std::vector<Eigen::Vector3d> inliers;
};

/// A point cloud in the world frame (metres). Optional per-point fields are either empty or have
/// exactly positions.size() entries.
struct Cloud {
    std::vector<Eigen::Vector3d> positions;
    /// Unit normals, or empty. Inward (into the object) only once `normals_inward` is set.
    std::vector<Eigen::Vector3d> normals;
    bool normals_inward = false;
    /// World position of the sensor that saw each point, or empty when unknown.
    std::vector<Eigen::Vector3d> sensor_origins;
    /// Unit optical axis (camera +z) of the camera that saw each point, world frame, or empty
    /// when unknown (e.g. PCD scans, whose VIEWPOINT gives only an origin).
    std::vector<Eigen::Vector3d> sensor_axes;
    /// Organised clouds (height > 1, width·height == size) keep non-finite points as holes in
    /// the grid until a stage drops the structure (then width = size, height = 1).
    std::uint32_t width = 0, height = 1;
    /// The support plane removed by remove_plane, kept for later use (e.g. reachability).
    std::optional<Plane> support_plane;
    /// Dense points of the object before downsampling, kept for ray casting (may be empty).
    std::vector<Eigen::Vector3d> dense_positions;

    std::size_t size() const { return positions.size(); }
    bool organised() const { return height > 1; }
    bool has_normals() const { return !normals.empty(); }
    bool has_sensor_origins() const { return !sensor_origins.empty(); }
    bool has_sensor_axes() const { return !sensor_axes.empty(); }
    /// A copy of the fields of the points `keep` (in that order), unorganised; the support plane
    /// and dense points carry over.
    Cloud subset(const std::vector<std::uint32_t>& keep) const;
};

/// What a stage needs from its input and what it provides in its output, checked when the
/// pipeline is built (before any data is touched).
enum CloudField : std::uint32_t {
    kFieldNormals = 1u << 0,        ///< normals present
    kFieldInwardNormals = 1u << 1,  ///< normals oriented inward
    kFieldSensorOrigins = 1u << 2,  ///< sensor origins present
    kFieldOrganised = 1u << 3,      ///< organised grid
    kFieldSupportPlane = 1u << 4,   ///< a support plane was removed
};

struct StageContract {
    std::uint32_t needs = 0;    ///< fields the input must have
    std::uint32_t makes = 0;    ///< fields the output gains
    std::uint32_t removes = 0;  ///< fields the output loses (e.g. kFieldOrganised)
};

/// Per-run numbers a stage reports besides points in/out, e.g. {"removed_outliers", 312}.
struct StageReport {
    std::vector<std::pair<std::string, double>> counters;
    void add(const std::string& name, double value) { counters.emplace_back(name, value); }
};

}  // namespace fcgrasp
