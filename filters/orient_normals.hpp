#pragma once
/// Stage orient_normals: gives every normal the sign that makes it point INTO the object.
///
/// Methods:
/// - `raycast` (no extra input): the cloud itself becomes a skin of overlapping oriented discs
///   (RaycastScene); from each point `rays` jittered rays go out on each side of its normal and
///   count the skin crossings beyond the point's own neighbourhood. An odd count says the side is
///   inside (a ray from inside a closed surface leaves it an odd number of times), an even count
///   (e.g. an escape) says outside. Each side takes the majority of its rays; the point is decided
///   when the two sides disagree. Otherwise (both sides escape, as on open clouds such as a single
///   view, or both see walls) it is undecided and resolved by the viewpoint rule when the cloud has
///   sensor origins, else from its decided nearest neighbours (n·n_neighbour > 0 by majority),
///   growing outwards from the decided points.
///   Assumptions: the object is sampled all round (closed) or undecided points are resolvable;
///   walls are thicker than about two disc radii; sampling is roughly even.
/// - `viewpoint`: needs sensor origins; a surface seen from a sensor faces it, so the inward
///   normal points away from it: n·(p − origin) > 0.
/// - `mesh`: orients each normal like the nearest face of a closed reference mesh (in the cloud's
///   frame), found by casting along ±n.
#include <cstdint>
#include <memory>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

struct TriangleMesh;

struct OrientNormalsParams {
    std::string method = "raycast";  ///< raycast | viewpoint | mesh
    int rays = 5;                    ///< raycast: rays per side, odd, >= 1
    double jitter_deg = 10;  ///< raycast: half angle of the ray jitter cone, degrees, [0, 90)
    /// raycast: disc radius = scale × local spacing, where the local spacing of a point is the
    /// mean distance to its 8 nearest neighbours (metres); > 0. 1 makes a closed skin on clouds
    /// sampled uniformly by area.
    double disc_radius_scale = 1.0;
    std::string mesh;  ///< mesh: path to the mesh (PLY/OBJ/STL), same frame as the cloud
    std::string mesh_units = "m";  ///< mesh: m | mm
    std::uint64_t seed = 1;        ///< raycast: seed of the per-point ray jitter
    /// Throws InputError("orient_normals", ...) naming the parameter, e.g.
    /// "rays = 4 must be odd and >= 1".
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("method", method, "raycast | viewpoint | mesh");
        v("rays", rays, "raycast: rays per side, odd, >= 1");
        v("jitter_deg", jitter_deg, "raycast: ray jitter cone, degrees");
        v("disc_radius_scale", disc_radius_scale, "raycast: disc radius / local point spacing");
        v("mesh", mesh, "mesh: path to the mesh (PLY/OBJ/STL)");
        v("mesh_units", mesh_units, "mesh: m | mm");
        v("seed", seed, "raycast: seed of the ray jitter");
    }
};

/// Every method: where a point's sensor is known and the point was observed (no "observed" field,
/// or observed = 1), its inward normal ends up pointing away from that sensor (a seen surface
/// faces its sensor); raycast and mesh count the normals this overrules
/// ("turned_away_from_sensor").
///
/// Contract: needs normals (and sensors for method viewpoint); makes inward normals
/// (normals_inward = true); positions and every other field unchanged. Report: "flipped" (all
/// methods); raycast adds "undecided", "resolved_from_neighbours", "resolved_from_viewpoint" and
/// "unresolved" (undecided points with no decided point connected to them through nearest
/// neighbours: left as given); mesh adds "nearest_centroid" (points whose ±n rays missed the mesh,
/// matched to the nearest face centroid).
class OrientNormals : public Stage<OrientNormals> {
  public:
    using Params = OrientNormalsParams;
    static constexpr const char* kName = "orient_normals";
    static constexpr const char* kDoc =
        "turn the normals to point into the object: raycast | viewpoint | mesh";
    /// From the parameters: method viewpoint also needs sensors.
    StageContract contract() const;
    /// Validates the parameters and, for method mesh, loads the mesh (throws InputError naming
    /// the mesh's path for a bad or open mesh).
    explicit OrientNormals(const Params& params);
    /// New normals for the same points. Throws InputError("orient_normals", ...) for a cloud
    /// without normals or with a zero normal, and for method viewpoint on a cloud without
    /// sensors.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
    std::shared_ptr<const TriangleMesh> mesh_;  ///< method mesh
};

}  // namespace fcgrasp
