#pragma once
/// segment_objects: the objects standing on the support plane, each labelled in the field
/// `object`, so that the runner completes and grasps them one by one.
#include <array>
#include <cstdint>
#include <string>

#include "filters/stage.hpp"

namespace fcgrasp {

/// Which objects segment_objects keeps.
enum class ObjectPick {
    kAll,    ///< every object (the largest max_objects)
    kPixel,  ///< the object under SegmentObjectsParams::pixel
    kPoint,  ///< the object nearest SegmentObjectsParams::point
};

/// "all", "pixel" or "point" to ObjectPick; throws InputError("segment_objects", ...) otherwise.
ObjectPick object_pick_from_name(const std::string& name);
const char* object_pick_name(ObjectPick pick);

struct SegmentObjectsParams {
    /// Link distance between points of one object, metres, > 0; 2.5 times the points' median
    /// spacing when that is larger (a sparse scan).
    double tolerance = 0.01;
    int min_points = 40;  ///< smaller clusters are noise, not objects, points, >= 1
    /// An object reaches at most this high above the support plane; a cluster reaching higher is
    /// part of something tall (a chair, a wall, a person) and dropped. Metres, > 0.
    double max_height = 0.35;
    /// Hand-size limit: a cluster whose footprint or height is larger (a wall, a chair, a table
    /// edge) is not an object a hand grasps. Metres, > 0.
    double max_extent = 0.30;
    /// A cluster whose largest side is smaller is no object a four-fingered hand grasps (a chair's
    /// wheel, a cable, a fragment of something the filters cut away). Metres, [0, max_extent).
    double min_extent = 0.04;
    /// A cluster whose centroid's foot on the support plane lies farther than this outside the
    /// plane's seen extent (its inliers' convex hull) is background behind or beside the
    /// support, metres, >= 0.
    double support_margin = 0.03;
    /// A cluster with a point within this many pixels of the image border, or of the edge of the
    /// region that has depth along its row or column, is cut by it (its unseen part may be
    /// anything) and dropped; 0 keeps them. Pixels, >= 0.
    int border_px = 8;
    int max_objects = 16;  ///< the largest this many objects are kept, >= 1
    /// Split a cluster into its large locally convex parts (objects touching meet at concave
    /// creases; filters/convex_parts.hpp), each of >= 15% of it and min_points.
    bool split_touching = false;
    ObjectPick pick = ObjectPick::kAll;       ///< all | pixel | point
    std::array<double, 2> pixel = {-1, -1};   ///< [u, v] = (column, row) for pick = pixel
    std::array<double, 3> point = {0, 0, 0};  ///< world point for pick = point, metres
    double pick_distance = 0.02;  ///< a picked point or pixel at most this from its object, m
    /// Throws InputError("segment_objects", ...) naming the parameter.
    void validate() const;
    template <class V>
    void visit(V& v) {
        v("tolerance", tolerance, "link distance between points of one object, metres, > 0");
        v("min_points", min_points, "smallest object, points, >= 1");
        v("max_height", max_height, "highest object point above the support plane, metres");
        v("max_extent", max_extent, "hand-size limit on an object's footprint and height, m");
        v("min_extent", min_extent, "smallest largest side of an object, metres");
        v("support_margin", support_margin,
          "how far beyond the support plane's seen extent an object may stand, metres");
        v("border_px", border_px, "objects this close to the image border are cut; 0 keeps them");
        v("max_objects", max_objects, "the largest this many objects are kept, >= 1");
        v("split_touching", split_touching,
          "split clusters into their large locally convex parts (objects touching)");
        v.choice("pick", pick, object_pick_from_name, object_pick_name, "all | pixel | point");
        v("pixel", pixel, "[u, v] (column, row) of the object for pick = pixel");
        v("point", point, "world point on the object for pick = point, metres");
        v("pick_distance", pick_distance, "largest distance of a pick from its object, metres");
    }
};

/// Contract: needs nothing; reads the support plane, the depth image and a detector's mask when
/// the context has them; selects, and adds the field `object` (ids 1, 2, ... by size, or the
/// mask's values), PipelineContext::objects and ::object_labels.
///
/// With a support plane (remove_plane's): points below it are dropped, and so are clusters that
/// reach higher than max_height above it or whose centroid's foot lies more than support_margin
/// outside its inliers' convex hull. With a
/// detector's mask (source key `object_mask`), each distinct non-zero label is one object and a
/// point takes the label of the pixel it projects to. Otherwise objects are the Euclidean
/// clusters at `tolerance`; a cluster is dropped when it has fewer than min_points, is larger
/// than max_extent (footprint side or height) or smaller than min_extent, or touches the image
/// border or the edge of the region with depth. The largest
/// max_objects are kept. A pick keeps one object: the one whose pixels hold `pixel` (or the
/// nearest within pick_distance of the pixel's point), or the one nearest `point`.
/// Counters "objects", "dropped_below_support", "clusters_beyond_support", "clusters_too_small",
/// "clusters_too_high", "clusters_too_large", "clusters_cut_by_border",
/// "objects_over_max"; note "summary". Throws EmptyResultError when no object is left, and
/// InputError for a pick that is on a hole, the table, outside the image or on no object (saying
/// which), or a pixel pick on input without pixels.
class SegmentObjects : public Stage<SegmentObjects> {
  public:
    using Params = SegmentObjectsParams;
    static constexpr const char* kName = "segment_objects";
    static constexpr const char* kDoc =
        "label the objects standing on the support plane (one search each); pick one by pixel or "
        "point";
    StageContract contract() const;
    explicit SegmentObjects(const Params& p);
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
