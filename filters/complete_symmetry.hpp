#pragma once
/// Stage complete_symmetry: completes the unseen side of an object seen from one sensor by the
/// symmetry that best explains the view (Bohg et al., "Mind the gap: robotic grasping under
/// incomplete observation", ICRA 2011: most household objects are mirror- or rotationally
/// symmetric about a plane or an axis perpendicular to their support, and a candidate symmetry is
/// scored by what the camera did see).
///
/// Hypotheses, with a support plane (remove_plane's) of normal u:
/// - a mirror plane containing u (its normal every `angle_step_deg` about u, its offset every
///   `resolution` across the object);
/// - two perpendicular such planes (a box seen from a corner), around the best single planes;
/// - 2-fold, 4-fold and full rotation about an axis along u (its foot every `resolution` over and
///   around the object, coarse then fine); the full rotation is scored on 12 copies 30° apart.
/// Without a support plane: mirror planes whose normals cover a hemisphere.
///
/// Score: each hypothesis maps a fixed sample of the seen points (`evaluation_points`) to their
/// completed copies and asks the sensor about each (geometry/range_buffer.hpp, built from the
/// source's depth image, or else from the dense scene points, or else from the cloud): a copy in
/// space the sensor saw as empty (nearer than the measured surface by more than `tolerance`) or
/// below the support plane is a violation; one on the measured surface explains nothing new; one
/// behind it or where nothing was measured is new surface. A hypothesis is acceptable when at most
/// `max_violations` of its copies are violations and at least `min_inferred` are new; of those the
/// most compact wins (the least mean distance of its copies from the seen points' centroid, plus
/// 10 × its violation share): a plane or axis farther back than the object's own fills space
/// the view cannot rule out, so the nearest consistent one is the object's.
///
/// Output: the seen points, then the copies of every seen point that the winning hypothesis puts
/// on new surface, with the mirrored or rotated inward normals of their sources (not re-oriented
/// by the viewpoint), the same sensor, their sources' other fields, and the field `observed`
/// (1 seen, 0 inferred). When no hypothesis is acceptable, or the cloud was seen by more than one
/// sensor, the cloud is left as it was and the report says why.
#include <cstdint>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

struct CompleteSymmetryParams {
    std::string kind = "auto";     ///< auto | mirror | rotational: the hypotheses tried
    double angle_step_deg = 5.0;   ///< orientation step of mirror planes, degrees, (0, 45]
    double resolution = 0.005;     ///< step of plane offsets and axis positions, metres, > 0
    double tolerance = 0.01;       ///< metres a copy may lie in front of the seen surface, >= 0
    double max_violations = 0.05;  ///< largest share of copies in seen-empty space, [0, 1)
    double min_inferred = 0.25;    ///< smallest share of copies on new surface, (0, 1]
    int evaluation_points = 256;   ///< seen points each hypothesis is scored on, >= 16
    double bin_deg = 0.25;         ///< direction bins of the sensor's range buffer, degrees, > 0
    /// Largest share of the completed object's points that may be inferred (after thinning):
    /// a camera sees about half of an object, so much more is a guess, (0, 1].
    double max_inferred_share = 0.6;
    /// Largest share of a hypothesis's new surface that may project outside the object's seen
    /// silhouette in the depth image (behind another object, or beside it), [0, 1]; 1 = no test.
    double max_outside_silhouette = 0.1;
    int silhouette_margin_px = 2;  ///< the silhouette's widening beyond the points' spacing, px
    /// Throws InputError("complete_symmetry", ...) naming the parameter.
    void validate() const;
    template <class V>
    void visit(V& v) {
        v("kind", kind, "auto | mirror | rotational");
        v("angle_step_deg", angle_step_deg, "orientation step of mirror planes, degrees");
        v("resolution", resolution, "step of plane offsets and axis positions, metres");
        v("tolerance", tolerance, "metres a copy may lie in front of the seen surface");
        v("max_violations", max_violations, "largest share of copies in seen-empty space");
        v("min_inferred", min_inferred, "smallest share of copies on new surface");
        v("evaluation_points", evaluation_points, "seen points each hypothesis is scored on");
        v("bin_deg", bin_deg, "direction bins of the sensor's range buffer, degrees");
        v("max_inferred_share", max_inferred_share,
          "largest share of the completed object inferred (after thinning)");
        v("max_outside_silhouette", max_outside_silhouette,
          "largest share of new surface outside the object's silhouette in the image");
        v("silhouette_margin_px", silhouette_margin_px, "widening of the silhouette, pixels");
    }
};

/// Contract: needs inward normals and a sensor; adds the field `observed`. Report: "completed"
/// (1 or 0), "hypotheses", "inferred_points", "violation_share", "inferred_share", "score";
/// notes "symmetry" (its kind: mirror, two mirrors, 2-fold rotation, 4-fold rotation, rotation),
/// "plane" / "axis" (its parameters) or "reason" (why nothing was completed), and "summary".
class CompleteSymmetry : public Stage<CompleteSymmetry> {
  public:
    using Params = CompleteSymmetryParams;
    static constexpr const char* kName = "complete_symmetry";
    static constexpr const char* kDoc =
        "complete the unseen side of a single view by its best mirror or rotational symmetry";
    StageContract contract() const;
    explicit CompleteSymmetry(const Params& params);
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
