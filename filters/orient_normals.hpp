#pragma once
/// Stage orient_normals: gives every normal the sign that makes it point INTO the object.
///
/// Methods:
/// - `raycast` (no extra input), the default: ray votes decided jointly over the k-NN graph.
///   1. Votes. The cloud itself becomes a skin of overlapping oriented discs (RaycastScene); from
///      each point `rays` jittered rays go out on each side of its normal and count the skin
///      crossings beyond the point's own neighbourhood. An odd count says the side is inside (a ray
///      from inside a closed surface leaves it an odd number of times), an even count (e.g. an
///      escape) says outside. A point's evidence is the share of its +n rays that see the inside
///      minus the share of its −n rays that do, in [−1, 1]; 0 when both sides agree (both escape,
///      as through the holes of real scans and on open clouds, or both see walls). Where a point
///      was observed by a sensor whose position is known, the viewpoint adds its own evidence (a
///      seen surface faces its sensor), fading within 10° of grazing.
///   2. Consistency. The signs are decided jointly over Hoppe's k-NN graph, whose edges say that
///      two neighbours on one smooth sheet have normals of the same sign: the exact best labelling
///      on its maximum spanning forest (geometry/orientation_graph.hpp). So a few confident points
///      fix the sign of their whole smooth region and votes broken by holes, noise or stray
///      points are overruled by their neighbours, while a region whose own votes are strong enough
///      (against `smoothness` per edge) keeps them.
///   Assumptions: walls thicker than about two disc radii; roughly even sampling; some part of
///   each connected piece of surface sees its inside through the rays or faces a known sensor.
/// - `consistent`: Hoppe's propagation alone (the classic method, e.g. Open3D's
///   orient_normals_consistent_tangent_plane): no edge of the spanning forest breaks, and each
///   connected piece takes its sign from the viewpoint when a sensor position is known, else from
///   its summed ray votes.
/// - `viewpoint`: needs sensor origins; a surface seen from a sensor faces it, so the inward
///   normal points away from it: n·(p − origin) > 0.
/// - `mesh`: orients each normal like the nearest face of a closed reference mesh (in the cloud's
///   frame), found by casting along ±n.
///
/// Every method adds the per-point field `orientation_confidence` in 0..1 (written to
/// points.pcd): raycast and consistent from the labelling (geometry/orientation_graph.hpp: how
/// much the best labelling loses when the point takes the other sign, times how many of its
/// neighbours agree, how strongly it is linked to them and how densely evidence covers its
/// connected piece); viewpoint 1, falling to 0 within 10° of grazing; mesh 1 where a ray found
/// the mesh and 0 where only the nearest centroid did; 0 for a normal the sensor rule turned.
#include <cstdint>
#include <memory>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

struct TriangleMesh;

struct OrientNormalsParams {
    std::string method = "raycast";  ///< raycast | consistent | viewpoint | mesh
    int rays = 5;                    ///< raycast, consistent: rays per side, odd, >= 1
    double jitter_deg = 10;  ///< raycast: half angle of the ray jitter cone, degrees, [0, 90)
    /// raycast: disc radius = scale × local spacing, where the local spacing of a point is the
    /// mean distance to its 8 nearest neighbours (metres); > 0. 1 makes a closed skin on clouds
    /// sampled uniformly by area.
    double disc_radius_scale = 1.0;
    /// raycast, consistent: neighbours of each point in the consistency graph, [1, 256].
    int k = 16;
    /// raycast: the weight of one full-strength graph edge against one point's full evidence; a
    /// region breaks from its neighbours only where its own summed evidence outweighs twice the
    /// edges that join it. > 0. Measured on the fused bunny (BENCHMARKS.md, "Orientation").
    double smoothness = 8.0;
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
        v("method", method, "raycast | consistent | viewpoint | mesh");
        v("rays", rays, "raycast, consistent: rays per side, odd, >= 1");
        v("jitter_deg", jitter_deg, "raycast: ray jitter cone, degrees");
        v("disc_radius_scale", disc_radius_scale, "raycast: disc radius / local point spacing");
        v("k", k, "raycast, consistent: neighbours in the consistency graph");
        v("smoothness", smoothness, "raycast: graph edge weight against one point's votes");
        v("mesh", mesh, "mesh: path to the mesh (PLY/OBJ/STL)");
        v("mesh_units", mesh_units, "mesh: m | mm");
        v("seed", seed, "raycast: seed of the ray jitter");
    }
};

/// Every method: where a point's sensor is known and the point was observed (no "observed" field,
/// or observed = 1), its inward normal ends up pointing away from that sensor (a seen surface
/// faces its sensor); raycast and mesh count the normals this overrules
/// ("turned_away_from_sensor") and give them confidence 0.
///
/// Contract: needs normals (and sensors for method viewpoint); makes inward normals
/// (normals_inward = true) and the field orientation_confidence; positions and every other field
/// unchanged. Report: "flipped" (all methods); raycast and consistent add "decided_by_votes"
/// (the point's own evidence agrees with its sign), "decided_by_propagation" (its sign came from
/// its neighbours), "votes_overruled" (of those, points whose own evidence said otherwise),
/// "undecided" (in a connected piece with no evidence at all: left as given, confidence 0),
/// "doubtful" (confidence below grasp.min_orientation_confidence's default, 0.5), "components"
/// and "components_without_evidence" of the graph, and "broken_edges" (spanning-forest edges the
/// labelling breaks); mesh adds "nearest_centroid" (points whose ±n rays missed the mesh, matched
/// to the nearest face centroid).
class OrientNormals : public Stage<OrientNormals> {
  public:
    using Params = OrientNormalsParams;
    static constexpr const char* kName = "orient_normals";
    static constexpr const char* kDoc =
        "turn the normals to point into the object: raycast | consistent | viewpoint | mesh";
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
