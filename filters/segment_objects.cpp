#include "filters/segment_objects.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "filters/convex_parts.hpp"
#include "filters/euclidean_clusters.hpp"
#include "filters/stages_common.hpp"
#include "geometry/knn_tree.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

constexpr std::uint32_t kNoObject = 0;
constexpr double kTouchingShare = 0.15;  // as select_cluster's warning

/// The support plane's frame: e1, e2 span the plane, n its normal towards the sensor.
struct PlaneFrame {
    Eigen::Vector3d n, e1, e2;
    double d = 0.0;
    explicit PlaneFrame(const Plane& p) : n(p.normal.normalized()), d(p.offset) {
        e1 = n.unitOrthogonal();
        e2 = n.cross(e1);
    }
    double height(const Eigen::Vector3d& q) const { return n.dot(q) + d; }
    Eigen::Vector2d foot(const Eigen::Vector3d& q) const { return {e1.dot(q), e2.dot(q)}; }
};

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

/// The convex hull of `p` (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
    std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
        return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
    });
    if (p.size() < 3) return p;
    std::vector<Eigen::Vector2d> h(2 * p.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
        h[k++] = p[i];
    }
    for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
        h[k++] = p[i - 1];
    }
    h.resize(k - 1);
    return h;
}

/// Whether `q` lies within `margin` of the counter-clockwise convex polygon `hull` (inside, or
/// outside by at most margin from every edge's line).
bool within_hull(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& q,
                 double margin) {
    if (hull.size() < 3) return true;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const Eigen::Vector2d& a = hull[i];
        const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
        const double len = (b - a).norm();
        if (len > 0.0 && cross(a, b, q) / len < -margin) return false;
    }
    return true;
}

/// The part of the image that has depth: per row its first and last valid column, per column its
/// first and last valid row. A depth camera's frame often has a margin without readings (a
/// Kinect's right-hand columns), so an object there is cut by the border of what was measured.
class ValidRegion {
  public:
    ValidRegion() = default;
    explicit ValidRegion(const DepthImage& image)
        : width_(image.width),
          height_(image.height),
          row_lo_(image.height, static_cast<int>(image.width)),
          row_hi_(image.height, -1),
          col_lo_(image.width, static_cast<int>(image.height)),
          col_hi_(image.width, -1) {
        for (std::uint32_t v = 0; v < height_; ++v)
            for (std::uint32_t u = 0; u < width_; ++u) {
                if (!(image.z_m[static_cast<std::size_t>(v) * width_ + u] > 0.0f)) continue;
                row_lo_[v] = std::min(row_lo_[v], static_cast<int>(u));
                row_hi_[v] = std::max(row_hi_[v], static_cast<int>(u));
                col_lo_[u] = std::min(col_lo_[u], static_cast<int>(v));
                col_hi_[u] = std::max(col_hi_[u], static_cast<int>(v));
            }
    }
    /// Whether pixel `px` lies within `margin` pixels of the image's border or of the measured
    /// region's edge along its row or column.
    bool near_edge(const Eigen::Vector2d& px, int margin) const {
        const long u = std::lround(px.x()), v = std::lround(px.y());
        if (u < margin || v < margin || u >= static_cast<long>(width_) - margin ||
            v >= static_cast<long>(height_) - margin)
            return true;
        return u - row_lo_[v] < margin || row_hi_[v] - u < margin || v - col_lo_[u] < margin ||
               col_hi_[u] - v < margin;
    }

  private:
    std::uint32_t width_ = 0, height_ = 0;
    std::vector<int> row_lo_, row_hi_, col_lo_, col_hi_;
};

/// Why a candidate was not kept, for the messages of a pick that lands on it.
enum class Dropped { kKept, kBelow, kHigh, kBeyond, kSmall, kLarge, kBorder, kOverMax };

const char* dropped_text(Dropped d) {
    switch (d) {
        case Dropped::kBelow:
            return "below the support plane";
        case Dropped::kHigh:
            return "in a cluster reaching higher above the support plane than max_height (part of "
                   "something tall)";
        case Dropped::kBeyond:
            return "in a cluster standing beyond the support plane's extent (background; see "
                   "support_margin)";
        case Dropped::kSmall:
            return "in a cluster smaller than min_points or min_extent";
        case Dropped::kLarge:
            return "in a cluster larger than max_extent (a wall or furniture, not an object a hand "
                   "grasps)";
        case Dropped::kBorder:
            return "in a cluster cut by the image border (see border_px)";
        case Dropped::kOverMax:
            return "in an object beyond the largest max_objects";
        default:
            return "on an object";
    }
}

std::string pixel_text(double u, double v) {
    return "(" + number_text(u) + ", " + number_text(v) + ")";
}

}  // namespace

ObjectPick object_pick_from_name(const std::string& name) {
    if (name == "all") return ObjectPick::kAll;
    if (name == "pixel") return ObjectPick::kPixel;
    if (name == "point") return ObjectPick::kPoint;
    throw InputError(SegmentObjects::kName, "pick = '" + name + "' must be all, pixel or point");
}

const char* object_pick_name(ObjectPick pick) {
    switch (pick) {
        case ObjectPick::kPixel:
            return "pixel";
        case ObjectPick::kPoint:
            return "point";
        default:
            return "all";
    }
}

void SegmentObjectsParams::validate() const {
    const auto positive = [](const char* key, double v) {
        if (!std::isfinite(v) || !(v > 0.0))
            throw InputError(SegmentObjects::kName,
                             std::string(key) + " = " + number_text(v) + " must be finite and > 0");
    };
    positive("tolerance", tolerance);
    positive("max_height", max_height);
    positive("max_extent", max_extent);
    if (!std::isfinite(min_extent) || min_extent < 0.0 || min_extent >= max_extent)
        throw InputError(SegmentObjects::kName, "min_extent = " + number_text(min_extent) +
                                                    " must be >= 0 and below max_extent");
    positive("pick_distance", pick_distance);
    if (!std::isfinite(support_margin) || support_margin < 0.0)
        throw InputError(SegmentObjects::kName, "support_margin = " + number_text(support_margin) +
                                                    " must be finite and >= 0");
    if (min_points < 1)
        throw InputError(SegmentObjects::kName,
                         "min_points = " + std::to_string(min_points) + " must be >= 1");
    if (border_px < 0)
        throw InputError(SegmentObjects::kName,
                         "border_px = " + std::to_string(border_px) + " must be >= 0");
    if (max_objects < 1)
        throw InputError(SegmentObjects::kName,
                         "max_objects = " + std::to_string(max_objects) + " must be >= 1");
    if (pick == ObjectPick::kPixel &&
        !(std::isfinite(pixel[0]) && std::isfinite(pixel[1]) && pixel[0] >= 0 && pixel[1] >= 0))
        throw InputError(SegmentObjects::kName, "pixel = " + pixel_text(pixel[0], pixel[1]) +
                                                    " must be a pixel (u, v >= 0) for pick = "
                                                    "pixel");
    if (!Eigen::Vector3d(point[0], point[1], point[2]).allFinite())
        throw InputError(SegmentObjects::kName, "point must be finite");
}

StageContract SegmentObjects::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

SegmentObjects::SegmentObjects(const Params& p) : params_(p) { params_.validate(); }

StageOutput SegmentObjects::compute(const Cloud& in, PipelineContext& context,
                                    StageReport& report) const {
    const std::size_t n = in.size();
    std::vector<Dropped> dropped(n, Dropped::kKept);
    const Sensor* camera =
        in.has_sensors() && in.sensors.front().intrinsics && !context.depth_images.empty()
            ? &in.sensors.front()
            : nullptr;
    // 1. What cannot belong to an object standing on the support.
    std::size_t below = 0, high = 0, beyond = 0;
    std::vector<Eigen::Vector2d> support_hull;
    // Objects stand on the side of the support where most of the scene above it is (the
    // plane's normal points to the mean sensor, which an unorganised scan only assumes).
    std::optional<Plane> support = context.support_plane;
    if (support) {
        std::size_t above = 0, under = 0;
        for (const Eigen::Vector3f& p : in.positions) {
            const double h = support->normal.dot(p.cast<double>()) + support->offset;
            above += h > 0.0 && h <= params_.max_height;
            under += h < 0.0 && h >= -params_.max_height;
        }
        if (under > above) {
            support->normal = -support->normal;
            support->offset = -support->offset;
        }
    }
    if (support) {
        const PlaneFrame frame(*support);
        std::vector<Eigen::Vector2d> feet;
        const auto& inliers = support->inliers;
        const std::size_t stride = std::max<std::size_t>(1, inliers.size() / 20000);
        for (std::size_t i = 0; i < inliers.size(); i += stride)
            feet.push_back(frame.foot(inliers[i].cast<double>()));
        const std::vector<Eigen::Vector2d> hull = convex_hull(std::move(feet));
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d q = in.positions[i].cast<double>();
            const double h = frame.height(q);
            if (h < 0.0) {
                dropped[i] = Dropped::kBelow;
                ++below;
            }
        }
        support_hull = std::move(hull);
    }
    report.add("dropped_below_support", static_cast<double>(below));

    std::vector<std::uint32_t> candidates;
    for (std::uint32_t i = 0; i < n; ++i)
        if (dropped[i] == Dropped::kKept) candidates.push_back(i);

    // 2. Objects: a detector's labels, or Euclidean clusters within the limits.
    std::vector<std::uint32_t> label(n, kNoObject);  // object id of each input point
    std::map<std::uint32_t, std::vector<std::uint32_t>> members;
    std::size_t small = 0, large = 0, border = 0, split = 0;
    const ValidRegion valid_region =
        camera ? ValidRegion(context.depth_images.front()) : ValidRegion();
    const auto split_touching = [&](const Cloud& cloud, const std::vector<std::uint32_t>& cluster) {
        // Objects touching meet at concave creases (LCCP, filters/convex_parts.hpp): each part of
        // at least kTouchingShare of the cluster and min_points is an object; the other points
        // join the part of their nearest point.
        std::vector<Eigen::Vector3f> pts;
        for (const std::uint32_t i : cluster) pts.push_back(cloud.positions[i]);
        const Eigen::Vector3d viewpoint =
            cloud.has_sensors() ? cloud.sensors.front().origin() : Eigen::Vector3d::Zero();
        const std::vector<std::uint32_t> part = convex_part_labels(pts, viewpoint);
        std::map<std::uint32_t, std::size_t> sizes;
        for (const std::uint32_t p : part) ++sizes[p];
        std::map<std::uint32_t, std::size_t> index;
        for (const auto& [p, count] : sizes)
            if (p != 0 && count >= static_cast<std::size_t>(params_.min_points) &&
                static_cast<double>(count) >= kTouchingShare * static_cast<double>(pts.size()))
                index.emplace(p, index.size());
        std::vector<std::vector<std::uint32_t>> parts(std::max<std::size_t>(1, index.size()));
        if (index.size() < 2) {
            parts[0] = cluster;
            return parts;
        }
        std::vector<Eigen::Vector3f> anchors;
        std::vector<std::size_t> anchor_part;
        for (std::size_t j = 0; j < pts.size(); ++j)
            if (index.count(part[j])) {
                anchors.push_back(pts[j]);
                anchor_part.push_back(index[part[j]]);
            }
        const KnnTree tree(anchors);
        std::vector<KnnTree::Neighbour> nn;
        for (std::size_t j = 0; j < pts.size(); ++j) {
            std::size_t k;
            if (index.count(part[j])) {
                k = index[part[j]];
            } else {
                tree.nearest_sorted(pts[j], 1, nn);
                k = anchor_part[nn[0].second];
            }
            parts[k].push_back(cluster[j]);
        }
        return parts;
    };
    if (context.object_mask) {
        if (!camera) throw InputError(kName, "an object mask needs the camera of a depth image");
        const LabelImage& mask = *context.object_mask;
        for (const std::uint32_t i : candidates) {
            const auto px = camera->project(in.positions[i].cast<double>());
            if (!px) continue;
            const long u = std::lround(px->x()), v = std::lround(px->y());
            if (u < 0 || v < 0 || u >= static_cast<long>(mask.width) ||
                v >= static_cast<long>(mask.height))
                continue;
            const std::uint16_t l = mask.labels[static_cast<std::size_t>(v) * mask.width + u];
            if (l != 0) members[l].push_back(i);
        }
    } else {
        std::vector<Eigen::Vector3f> points;
        points.reserve(candidates.size());
        for (const std::uint32_t i : candidates) points.push_back(in.positions[i]);
        // A sparse scan's neighbours are farther apart than the tolerance: link at 2.5 spacings.
        const double link = std::max(params_.tolerance, 2.5 * median_spacing(points));
        report.add("link_distance", link);
        const EuclideanClusters clusters = euclidean_clusters(points, link, kName);
        std::vector<std::vector<std::uint32_t>> of_cluster(clusters.sizes.size());
        for (std::size_t j = 0; j < candidates.size(); ++j)
            of_cluster[clusters.cluster_of_point[j]].push_back(candidates[j]);
        std::vector<std::vector<std::uint32_t>> kept;
        for (auto& cluster : of_cluster) {
            Dropped why = Dropped::kKept;
            if (cluster.size() < static_cast<std::size_t>(params_.min_points)) {
                why = Dropped::kSmall;
                ++small;
            } else {
                // The footprint's sides along the cluster's principal directions in the plane
                // (or in 3D without one), and its height.
                Eigen::Vector3d mean = Eigen::Vector3d::Zero();
                for (const std::uint32_t i : cluster) mean += in.positions[i].cast<double>();
                mean /= static_cast<double>(cluster.size());
                Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
                Eigen::Vector3d up = Eigen::Vector3d::Zero();
                if (support) up = support->normal.normalized();
                for (const std::uint32_t i : cluster) {
                    Eigen::Vector3d d = in.positions[i].cast<double>() - mean;
                    d -= up * up.dot(d);
                    cov += d * d.transpose();
                }
                const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
                Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
                for (const std::uint32_t i : cluster) {
                    const Eigen::Vector3d d = in.positions[i].cast<double>() - mean;
                    const Eigen::Vector3d c = eig.eigenvectors().transpose() * d;
                    lo = lo.cwiseMin(c);
                    hi = hi.cwiseMax(c);
                }
                double extent = (hi - lo).maxCoeff();
                if (support) {
                    double h_lo = 1e300, h_hi = -1e300;
                    for (const std::uint32_t i : cluster) {
                        const double h = up.dot(in.positions[i].cast<double>());
                        h_lo = std::min(h_lo, h);
                        h_hi = std::max(h_hi, h);
                    }
                    extent = std::max(extent, h_hi - h_lo);
                    // A part of something tall (a chair's foot, a wall's foot) is not an object.
                    if (h_hi + support->offset > params_.max_height) {
                        why = Dropped::kHigh;
                        ++high;
                    }
                }
                if (support && why == Dropped::kKept &&
                    !within_hull(support_hull, PlaneFrame(*support).foot(mean),
                                 params_.support_margin)) {
                    why = Dropped::kBeyond;
                    ++beyond;
                }
                if (why != Dropped::kKept) {
                } else if (extent > params_.max_extent) {
                    why = Dropped::kLarge;
                    ++large;
                } else if (extent < params_.min_extent) {
                    why = Dropped::kSmall;
                    ++small;
                } else if (camera && params_.border_px > 0) {
                    for (const std::uint32_t i : cluster) {
                        const auto px = camera->project(in.positions[i].cast<double>());
                        if (px && valid_region.near_edge(*px, params_.border_px)) {
                            why = Dropped::kBorder;
                            ++border;
                            break;
                        }
                    }
                }
            }
            if (why != Dropped::kKept) {
                for (const std::uint32_t i : cluster) dropped[i] = why;
                continue;
            }
            if (params_.split_touching &&
                cluster.size() >= 2 * static_cast<std::size_t>(params_.min_points)) {
                std::vector<std::vector<std::uint32_t>> parts = split_touching(in, cluster);
                split += parts.size() - 1;
                for (auto& part : parts) kept.push_back(std::move(part));
                continue;
            }
            kept.push_back(std::move(cluster));
        }
        // Ids 1, 2, ... largest first (ties: lowest first point).
        std::stable_sort(kept.begin(), kept.end(),
                         [](const auto& a, const auto& b) { return a.size() > b.size(); });
        for (std::size_t k = 0; k < kept.size(); ++k)
            members[static_cast<std::uint32_t>(k + 1)] = std::move(kept[k]);
    }
    report.add("clusters_too_small", static_cast<double>(small));
    report.add("clusters_beyond_support", static_cast<double>(beyond));
    report.add("touching_splits", static_cast<double>(split));
    report.add("clusters_too_high", static_cast<double>(high));
    report.add("clusters_too_large", static_cast<double>(large));
    report.add("clusters_cut_by_border", static_cast<double>(border));
    for (const auto& [id, pts] : members)
        for (const std::uint32_t i : pts) label[i] = id;

    // 3. A pick keeps one object.
    const auto object_near = [&](const Eigen::Vector3d& q, const std::string& what) {
        double best = std::numeric_limits<double>::infinity();
        std::uint32_t id = kNoObject, nearest = 0;
        for (std::uint32_t i = 0; i < n; ++i) {
            const double d = (in.positions[i].cast<double>() - q).norm();
            if (d < best) {
                best = d;
                nearest = i;
                id = label[i];
            }
        }
        if (best > params_.pick_distance || id == kNoObject) {
            std::string why =
                best > params_.pick_distance
                    ? "no point of the scene (after the earlier stages) is within "
                      "pick_distance = " +
                          number_text(params_.pick_distance) + " m of it"
                    : std::string("its nearest point is ") + dropped_text(dropped[nearest]);
            throw InputError(kName, what + " " + vector_text(q) + " m is on no object: " + why);
        }
        return id;
    };
    std::optional<std::uint32_t> picked;
    if (params_.pick == ObjectPick::kPoint) {
        picked = object_near({params_.point[0], params_.point[1], params_.point[2]}, "pick point");
    } else if (params_.pick == ObjectPick::kPixel) {
        const std::string what = "pick pixel " + pixel_text(params_.pixel[0], params_.pixel[1]);
        if (!camera)
            throw InputError(kName, what +
                                        ": the input has no pixels; a pixel pick needs a depth "
                                        "image or an organised PCD (use a pick point instead)");
        const DepthImage& image = context.depth_images.front();
        const long u = std::lround(params_.pixel[0]), v = std::lround(params_.pixel[1]);
        if (u >= static_cast<long>(image.width) || v >= static_cast<long>(image.height))
            throw InputError(kName, what + " is outside the " + std::to_string(image.width) +
                                        " x " + std::to_string(image.height) + " image");
        const float z = image.z_m[static_cast<std::size_t>(v) * image.width + u];
        if (!(z > 0.0f))
            throw InputError(kName, what + " is a hole of the depth image (no reading)");
        const Eigen::Vector3d q =
            camera->back_project(static_cast<double>(u), static_cast<double>(v), z);
        if (support && std::abs(PlaneFrame(*support).height(q)) < 0.5 * params_.tolerance + 0.01)
            throw InputError(kName, what + " at " + vector_text(q) +
                                        " m is on the support plane (the table), not an object");
        picked = object_near(q, what + " at");
    }
    std::vector<std::uint32_t> ids;
    for (const auto& [id, pts] : members)
        if (!picked || id == *picked) ids.push_back(id);
    // The largest max_objects.
    std::size_t over = 0;
    if (ids.size() > static_cast<std::size_t>(params_.max_objects)) {
        std::stable_sort(ids.begin(), ids.end(), [&](std::uint32_t a, std::uint32_t b) {
            return members[a].size() > members[b].size();
        });
        over = ids.size() - static_cast<std::size_t>(params_.max_objects);
        ids.resize(static_cast<std::size_t>(params_.max_objects));
        std::sort(ids.begin(), ids.end());
    }
    report.add("objects_over_max", static_cast<double>(over));
    std::vector<std::uint8_t> keep_object(n, 0);
    for (const std::uint32_t id : ids)
        for (const std::uint32_t i : members[id]) keep_object[i] = 1;
    std::vector<std::uint32_t> keep;
    std::vector<float> object_field;
    for (std::uint32_t i = 0; i < n; ++i) {
        if (!keep_object[i]) continue;
        keep.push_back(i);
        object_field.push_back(static_cast<float>(label[i]));
    }
    report.add("objects", static_cast<double>(ids.size()));
    require_points_left(kName, keep.size(), n,
                        "no object stands on the support plane within the limits (" +
                            std::to_string(small) + " clusters too small, " +
                            std::to_string(large) + " larger than max_extent, " +
                            std::to_string(border) + " cut by the image border); loosen them");

    // 4. The objects' table, and their pixels (objects.png): each object point claims the pixels
    // around its projection whose depth agrees with it.
    context.objects.clear();
    std::optional<LabelImage> labels;
    if (camera) {
        const DepthImage& image = context.depth_images.front();
        labels.emplace();
        labels->width = image.width;
        labels->height = image.height;
        labels->labels.assign(image.z_m.size(), 0);
    }
    std::vector<Eigen::Vector3f> kept_points;
    for (const std::uint32_t i : keep) kept_points.push_back(in.positions[i]);
    const double spacing = median_spacing(kept_points);
    std::vector<float> claimed(labels ? labels->labels.size() : 0,
                               std::numeric_limits<float>::infinity());
    for (const std::uint32_t id : ids) {
        ObjectInfo info;
        info.id = id;
        const std::vector<std::uint32_t>& pts = members[id];
        info.points = pts.size();
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
        for (const std::uint32_t i : pts) {
            const Eigen::Vector3d q = in.positions[i].cast<double>();
            info.centroid += q;
            lo = lo.cwiseMin(q);
            hi = hi.cwiseMax(q);
        }
        info.centroid /= static_cast<double>(pts.size());
        info.extent = hi - lo;
        if (labels) {
            const DepthImage& image = context.depth_images.front();
            const Eigen::Isometry3d T_sensor_world = camera->T_world_sensor.inverse();
            for (const std::uint32_t i : pts) {
                const Eigen::Vector3d c = T_sensor_world * in.positions[i].cast<double>();
                if (!(c.z() > 0.0)) continue;
                const auto px = camera->project(in.positions[i].cast<double>());
                const int r = static_cast<int>(std::ceil(spacing * camera->intrinsics->fx / c.z()));
                const long u0 = std::lround(px->x()), v0 = std::lround(px->y());
                const float tol = static_cast<float>(std::max(0.01, 2.0 * spacing));
                for (long v = v0 - r; v <= v0 + r; ++v) {
                    if (v < 0 || v >= static_cast<long>(image.height)) continue;
                    for (long u = u0 - r; u <= u0 + r; ++u) {
                        if (u < 0 || u >= static_cast<long>(image.width)) continue;
                        const std::size_t k = static_cast<std::size_t>(v) * image.width + u;
                        const float dz = std::abs(image.z_m[k] - static_cast<float>(c.z()));
                        if (!(image.z_m[k] > 0.0f) || dz > tol || dz >= claimed[k]) continue;
                        claimed[k] = dz;
                        labels->labels[k] = static_cast<std::uint16_t>(id);
                    }
                }
            }
        }
        context.objects.push_back(info);
    }
    if (labels) {
        std::map<std::uint32_t, std::array<int, 4>> boxes;
        for (std::uint32_t v = 0; v < labels->height; ++v)
            for (std::uint32_t u = 0; u < labels->width; ++u) {
                const std::uint16_t l =
                    labels->labels[static_cast<std::size_t>(v) * labels->width + u];
                if (l == 0) continue;
                auto [it, added] =
                    boxes.emplace(l, std::array<int, 4>{int(u), int(v), int(u), int(v)});
                if (added) continue;
                auto& b = it->second;
                b = {std::min(b[0], int(u)), std::min(b[1], int(v)), std::max(b[2], int(u)),
                     std::max(b[3], int(v))};
            }
        for (ObjectInfo& info : context.objects)
            if (boxes.count(info.id)) info.pixel_box = boxes[info.id];
    }
    context.object_labels = std::move(labels);
    std::string summary = std::to_string(ids.size()) + " object" + (ids.size() == 1 ? "" : "s");
    for (const ObjectInfo& info : context.objects)
        summary += (info.id == context.objects.front().id ? ": " : ", ") + std::string("#") +
                   std::to_string(info.id) + " " + std::to_string(info.points) + " points";
    report.note("summary", summary);
    StageOutput out = StageOutput::selection(std::move(keep));
    out.fields.push_back({kObjectField, std::move(object_field)});
    return out;
}

}  // namespace fcgrasp
