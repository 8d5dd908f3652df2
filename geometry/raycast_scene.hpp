#pragma once
/// Ray casting against triangle meshes and oriented discs with Embree 3, after Open3D's
/// RaycastingScene: one RAII object owns the Embree device and scene.
///
/// Assumptions: geometry is given in one world frame in metres and is converted to single
/// precision (Embree's), so keep coordinates within a few metres of the origin for sub-micrometre
/// accuracy. Triangles and discs are two-sided: a ray hits them from either side.
#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace fcgrasp {

/// One ray: the points origin + t·direction for t in [t_near, t_far]. `direction` need not be unit
/// length; t is measured in multiples of it (metres when it is unit).
struct Ray {
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();        ///< world frame, metres
    Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();    ///< world frame, non-zero
    double t_near = 0.0;                                     ///< >= 0
    double t_far = std::numeric_limits<double>::infinity();  ///< > t_near, may be inf
};

/// The first hit of a ray, or a miss (t = inf, ids = kInvalidId, normal zero).
struct RayHit {
    static constexpr std::uint32_t kInvalidId = std::numeric_limits<std::uint32_t>::max();
    double t = std::numeric_limits<double>::infinity();  ///< ray parameter of the hit
    std::uint32_t geometry_id = kInvalidId;              ///< as returned by add_triangles/add_discs
    std::uint32_t primitive_id = kInvalidId;             ///< face index or disc index
    /// Unit geometric normal, world frame: (v1 − v0) × (v2 − v0) normalised for a triangle
    /// (outward for counter-clockwise winding seen from outside), the given normal for a disc.
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    bool hit() const { return geometry_id != kInvalidId; }
};

/// An Embree device and scene. Add geometry, commit(), then query; adding geometry after commit()
/// requires another commit() before the next query. Queries are const and thread-safe after
/// commit(). Not copyable or movable (Embree's error callback points at this object's state).
class RaycastScene {
  public:
    /// Creates the device (`device_config` is Embree's rtcNewDevice configuration string, e.g.
    /// "threads=2"; empty for the defaults) and a robust scene. Throws InputError("raycast_scene",
    /// ...) if Embree cannot create the device.
    explicit RaycastScene(const std::string& device_config = "");
    ~RaycastScene();
    RaycastScene(const RaycastScene&) = delete;
    RaycastScene& operator=(const RaycastScene&) = delete;
    RaycastScene(RaycastScene&&) = delete;
    RaycastScene& operator=(RaycastScene&&) = delete;

    /// Adds a triangle mesh (world frame, metres) and returns its geometry id. Throws
    /// InputError("raycast_scene", ...) for no faces, non-finite vertices or face indices past the
    /// vertex list, and for any error Embree reports.
    std::uint32_t add_triangles(const std::vector<Eigen::Vector3d>& vertices,
                                const std::vector<std::array<std::uint32_t, 3>>& faces);

    /// Adds oriented discs (Embree's RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT): disc i is centred at
    /// centers[i] (metres), perpendicular to normals[i] (normalised here), with radius radii[i]
    /// (metres). Returns the geometry id. Throws InputError("raycast_scene", ...) for no discs,
    /// sizes that differ, non-finite values, zero normals or radii <= 0.
    std::uint32_t add_discs(const std::vector<Eigen::Vector3f>& centers,
                            const std::vector<Eigen::Vector3f>& normals,
                            const std::vector<double>& radii);

    /// Adds spheres of one radius (Embree's RTC_GEOMETRY_TYPE_SPHERE_POINT) centred at `centers`
    /// (metres): points without normals as solid obstacles. Hits report the sphere's normal.
    /// Throws InputError("raycast_scene", ...) for no spheres, non-finite centres or radius <= 0.
    std::uint32_t add_spheres(const std::vector<Eigen::Vector3f>& centers, double radius);

    /// Builds the acceleration structure. Throws InputError("raycast_scene", ...) with Embree's
    /// message if Embree reported an error.
    void commit();

    /// The first hit along the ray in [t_near, t_far]. Throws InputError("raycast_scene", ...) if
    /// the scene is not committed, the direction is zero or not finite, or t_near < 0.
    RayHit cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                double t_near = 0.0, double t_far = std::numeric_limits<double>::infinity()) const;

    /// cast() for every ray, in parallel (TBB); result i belongs to rays[i].
    std::vector<RayHit> cast_many(const std::vector<Ray>& rays) const;

    /// Every hit along the ray in [t_near, t_far], nearest first, by repeated casts each starting
    /// just past the previous hit; at most `max_hits`. Throws like cast().
    std::vector<RayHit> cast_all(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                 double t_near = 0.0,
                                 double t_far = std::numeric_limits<double>::infinity(),
                                 std::size_t max_hits = 100000) const;

    /// The number of surface crossings along origin + t·direction, t > 0: hits are collected by
    /// repeated casts, each starting just past the previous hit, and hits closer than
    /// `merge_distance` (in t) to the previous one count as the same crossing (a ray through a
    /// shared edge hits both faces). For a closed mesh the count is odd from inside and even from
    /// outside, unless the ray grazes an edge or a vertex tangentially.
    int count_crossings(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                        double t_near = 0.0, double merge_distance = 1e-6) const;

  private:
    struct Geometry;
    struct ErrorLog;
    RayHit intersect(const Ray& ray) const;
    void check_ray(const Ray& ray) const;
    void throw_if_error(const std::string& when);

    std::unique_ptr<ErrorLog> errors_;
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::vector<Geometry> geometries_;  ///< indexed by geometry id
    bool committed_ = false;
};

}  // namespace fcgrasp
