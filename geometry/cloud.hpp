#pragma once
/// The data that flows between pipeline stages: a point cloud as a set of named per-point arrays
/// (Open3D's t::geometry::PointCloud layout), a small table of the sensors that saw it, and the
/// pipeline-wide context that stages read and add to.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace fcgrasp {

struct TriangleMesh;  // geometry/triangle_mesh.hpp

/// Pinhole intrinsics of a depth camera, pixels. Pixel (u, v) is (column, row), the centre of the
/// top-left pixel is (0, 0); no skew, no distortion (the depth image is taken as rectified).
struct Intrinsics {
    double fx = 0.0;  ///< focal length along u, pixels, finite and > 0
    double fy = 0.0;  ///< focal length along v, pixels, finite and > 0
    double cx = 0.0;  ///< principal point column, pixels, finite
    double cy = 0.0;  ///< principal point row, pixels, finite
    /// Throws InputError("intrinsics.fx", "= 0 must be finite and > 0") and the like.
    void validate() const;
};

/// One sensor that saw points of a cloud: where it was and, for a camera, where it looked.
struct Sensor {
    /// Pose of the sensor frame in the world (world = T·p), metres. For a camera the frame is
    /// x right, y down, z forward (the optical axis).
    Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();
    /// True for a camera whose optical axis is known (depth images); false when only the
    /// position is (a PCD VIEWPOINT, a scan's pose).
    bool has_axis = false;
    /// True when the position is the real sensor's (a depth camera, a PCD VIEWPOINT, a source's
    /// `viewpoint:`); false when it is only assumed (a scan's pose puts it at the scan frame's
    /// origin, which for e.g. the Stanford scans is not where the scanner was). Only a known
    /// position may overrule an orientation (a seen surface faces its sensor).
    bool position_known = true;
    /// The camera's intrinsics and image size (pixels), when it was a depth image.
    std::optional<Intrinsics> intrinsics;
    std::uint32_t image_width = 0, image_height = 0;

    Eigen::Vector3d origin() const { return T_world_sensor.translation(); }
    /// The pixel (u, v) that world point `p` projects to, or nothing when the sensor has no
    /// intrinsics or `p` is not in front of it (z <= 0). Not clipped to the image.
    std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p) const;
    /// The world point at depth `z_m` (along the optical axis) of pixel (u, v); intrinsics needed.
    Eigen::Vector3d back_project(double u, double v, double z_m) const;
    /// Unit optical axis (+z of the sensor frame) in the world frame.
    Eigen::Vector3d axis() const { return T_world_sensor.linear().col(2).normalized(); }
};

/// Within this angle (degrees) of a normal perpendicular to the line of sight, which side of a
/// surface faces its sensor is decided by the noise of the estimated normal, not by the surface:
/// the sensor rule (a seen surface faces its sensor) only acts beyond it.
inline constexpr double kSensorGrazingDeg = 10.0;

/// A named per-point scalar field (float32), e.g. "observed" (0 or 1) or
/// "orientation_confidence" (0..1), carried through every stage.
struct PointField {
    std::string name;
    std::vector<float> values;
};

/// The field orient_normals adds: per point, how sure its normal's sign is, in 0..1 (see
/// geometry/orientation_graph.hpp); grasp.min_orientation_confidence filters on it.
inline constexpr const char* kOrientationConfidenceField = "orientation_confidence";

/// The field estimate_normals adds: per point, the surface variation of its neighbourhood,
/// λ0 / (λ0 + λ1 + λ2) of its covariance (Pauly, Gross and Kobbelt 2002; PCL's `curvature`): 0 on
/// a plane, at most 1/3. Near an edge or a corner it is large, and the estimated normal there is
/// a blur of the faces' normals; grasp.max_surface_variation filters on it.
inline constexpr const char* kSurfaceVariationField = "surface_variation";

/// The field segment_objects adds: per point, the id (>= 1, as float) of the object it belongs to.
/// Once a cloud has it, the runner runs every later stage and the search once per object.
inline constexpr const char* kObjectField = "object";

/// One object segment_objects found, as the grasps document reports it.
struct ObjectInfo {
    std::uint32_t id = 0;    ///< the `object` field's value, >= 1
    std::size_t points = 0;  ///< its seen points when segmented (after downsampling)
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< world, metres
    Eigen::Vector3d extent = Eigen::Vector3d::Zero();    ///< world axis-aligned box size, metres
    /// Its box in the sensor's image, [u_min, v_min, u_max, v_max] pixels, when it has one.
    std::optional<std::array<int, 4>> pixel_box;
};

/// A label image of the sensor's size (0 = no object), row-major: a detector's mask in, the
/// objects found out (objects.png).
struct LabelImage {
    std::uint32_t width = 0, height = 0;
    std::vector<std::uint16_t> labels;
};

/// A point cloud in the world frame (metres). Every per-point array is either empty or has
/// exactly size() entries, and every position is finite: sources drop the holes of organised
/// scans and depth images (and count them), so stages never re-scan for them.
///
/// Positions and normals are contiguous float32 triples (12 bytes a point, the N x 3 layout of
/// Open3D and numpy and an Embree FLOAT3 buffer); the grasp search gets them as double.
struct Cloud {
    std::vector<Eigen::Vector3f> positions;
    /// Unit normals, or empty. Inward (into the object) only once `normals_inward` is set.
    std::vector<Eigen::Vector3f> normals;
    bool normals_inward = false;
    /// The sensors that saw the points (empty when unknown). With one sensor every point is its.
    std::vector<Sensor> sensors;
    /// Per point, its index into `sensors`; empty when there are fewer than two sensors.
    std::vector<std::uint16_t> sensor_ids;
    /// Further named per-point fields, in the order they were added.
    std::vector<PointField> fields;

    std::size_t size() const { return positions.size(); }
    bool empty() const { return positions.empty(); }
    bool has_normals() const { return !normals.empty(); }
    bool has_sensors() const { return !sensors.empty(); }
    /// True when every point's sensor has a known optical axis (depth images).
    bool has_sensor_axes() const;
    /// The sensor of point i (has_sensors() must hold).
    const Sensor& sensor_of(std::size_t i) const {
        return sensors[sensor_ids.empty() ? 0 : sensor_ids[i]];
    }

    /// The field named `name`, or nullptr.
    const std::vector<float>* field(const std::string& name) const;
    std::vector<float>* field(const std::string& name);
    /// The field named `name`, added with `initial` at every point when absent.
    std::vector<float>& add_field(const std::string& name, float initial = 0.0f);

    /// Keeps the points `keep` (strictly ascending indices) of every per-point array, compacting
    /// in place: no allocation. Throws std::invalid_argument if `keep` is not ascending or out of
    /// range.
    void keep(const std::vector<std::uint32_t>& keep);
    /// A copy of the points `indices` (any order, repeats allowed) with every per-point array;
    /// sensors carry over.
    Cloud subset(const std::vector<std::uint32_t>& indices) const;
    /// Appends `other` (fusion): its sensors are appended to this cloud's table and its points'
    /// sensor ids shifted. Normals (and each named field) are kept only when both clouds have
    /// them; normals_inward only when both have it. Throws std::length_error past 65535 sensors.
    void append(const Cloud& other);
};

/// A plane n·x + d = 0 (n unit) with the points that were found on it, world frame, metres.
struct Plane {
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double offset = 0.0;
    std::vector<Eigen::Vector3f> inliers;
};

/// One depth image of the source, metres along the optical axis per pixel (0 = no reading),
/// row-major, for the sensor of the same index.
struct DepthImage {
    std::uint32_t sensor = 0;
    std::uint32_t width = 0, height = 0;
    std::vector<float> z_m;
};

/// Pipeline-wide state that is not per point: built up by the source and the stages, read by
/// later stages and the grasp step. One per run, never copied with the cloud.
struct PipelineContext {
    /// The support plane removed by remove_plane (e.g. the table), for reachability.
    std::optional<Plane> support_plane;
    /// Points of the scene before downsampling (set by the first voxel_downsample), the
    /// obstacles of the reachability test.
    std::vector<Eigen::Vector3f> dense_positions;
    /// The depth images of a depth source, one per sensor (also of an organised scan whose
    /// camera the source could fit).
    std::vector<DepthImage> depth_images;
    /// A detector's object labels for the first sensor's image (source key `object_mask`).
    std::optional<LabelImage> object_mask;
    /// The objects segment_objects kept, by id, and their pixels in the first sensor's image.
    std::vector<ObjectInfo> objects;
    std::optional<LabelImage> object_labels;
    /// A mesh source's triangles (the hand's collision test collides with them, issue 27).
    std::shared_ptr<const TriangleMesh> mesh;
    /// The run's cancel flag (Ctrl-C): long stages poll it and throw InputError("interrupted").
    const std::atomic<bool>* cancel = nullptr;
};

/// Per-point fields of a cloud, as bits, for the stage contracts.
enum CloudField : std::uint32_t {
    kFieldNormals = 1u << 0,        ///< normals present
    kFieldInwardNormals = 1u << 1,  ///< normals oriented inward
    kFieldSensors = 1u << 2,        ///< the sensor of each point is known (its position)
    kFieldSensorAxes = 1u << 3,     ///< ... and its optical axis (depth images)
};

/// Items of the pipeline context, as bits, for the stage contracts.
enum ContextItem : std::uint32_t {
    kContextSupportPlane = 1u << 0,  ///< a support plane was removed
    kContextDensePoints = 1u << 1,   ///< the dense points before downsampling
    kContextDepthImages = 1u << 2,   ///< the source's depth images
};

/// What a stage needs and provides, checked when the pipeline is built (before any data is
/// read). Built from the stage's parameters: e.g. orient_normals needs sensors only for method
/// viewpoint.
struct StageContract {
    std::uint32_t needs = 0;    ///< CloudField bits the input must have
    std::uint32_t makes = 0;    ///< CloudField bits the output gains
    std::uint32_t removes = 0;  ///< CloudField bits the output loses
    std::uint32_t reads = 0;    ///< ContextItem bits that must have been added before
    std::uint32_t adds = 0;     ///< ContextItem bits this stage adds
    /// True when the stage returns a selection of its input's points (the runner compacts every
    /// per-point array in place); false when it returns new data.
    bool selects = false;
};

/// Per-run numbers a stage reports besides points in/out, e.g. {"removed_outliers", 312}.
struct StageReport {
    std::vector<std::pair<std::string, double>> counters;
    /// Text a stage reports, e.g. {"symmetry", "mirror"}; a note named "summary" is also shown
    /// in the run's progress line of the stage.
    std::vector<std::pair<std::string, std::string>> notes;
    void add(const std::string& name, double value) { counters.emplace_back(name, value); }
    void note(const std::string& name, const std::string& text) { notes.emplace_back(name, text); }
};

/// What one stage returns; apply_stage_output() turns it into the next cloud.
struct StageOutput {
    /// A selection of the input's points, strictly ascending (selecting stages).
    std::optional<std::vector<std::uint32_t>> keep;
    /// New points that replace the input (e.g. voxel centroids).
    std::optional<Cloud> cloud;
    /// New normals for the same points, with their orientation state.
    std::optional<std::vector<Eigen::Vector3f>> normals;
    bool normals_inward = false;
    /// Per-point fields to add or replace, for the points after `keep` / of `cloud`.
    std::vector<PointField> fields;

    static StageOutput selection(std::vector<std::uint32_t> kept);
    static StageOutput new_cloud(Cloud cloud);
    static StageOutput new_normals(std::vector<Eigen::Vector3f> normals, bool inward);
};

/// Applies `out` to `cloud` in place: compacts by `keep`, or replaces it with `out.cloud`, then
/// sets the normals and fields. Throws std::invalid_argument for sizes that do not match.
void apply_stage_output(Cloud& cloud, StageOutput&& out);

/// The positions as double (for the search and for geometry in double precision).
std::vector<Eigen::Vector3d> to_double(const std::vector<Eigen::Vector3f>& v);
/// The vectors as float32.
std::vector<Eigen::Vector3f> to_float(const std::vector<Eigen::Vector3d>& v);

}  // namespace fcgrasp
