#include "filters/complete_symmetry.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <unordered_set>

#include "geometry/knn_tree.hpp"
#include "geometry/number_text.hpp"
#include "geometry/range_buffer.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

constexpr const char* kStage = CompleteSymmetry::kName;
constexpr int kSweepCopies = 12;       // the full rotation is scored on copies 30° apart
constexpr int kFinalSweepCopies = 36;  // and completed with copies 10° apart
constexpr double kViolationWeight = 10.0;
constexpr double kCompactnessWeight = 0.2;
constexpr int kCoarseAxisSteps = 3;           // the axis search's coarse grid: 3 × resolution
constexpr double kGainCellResolutions = 2.0;  // cells of new surface: 2 × resolution
constexpr int kFineSteps = 4;                 // a finer search divides the coarse step by this
// Inferred points are thinned to cells of this many seen spacings (0.5 lost the rendered upright
// cylinder's completion in test_single_view_truth).
constexpr double kThinningSpacings = 1.0;

/// A rigid or reflecting map of points and normals: p' = A p + b, n' = A n.
struct Map {
    Eigen::Matrix3f A = Eigen::Matrix3f::Identity();
    Eigen::Vector3f b = Eigen::Vector3f::Zero();
    Eigen::Vector3f operator()(const Eigen::Vector3f& p) const { return A * p + b; }
};

Map mirror(const Eigen::Vector3f& m, float d) {  // the plane m·x = d, m unit
    Map t;
    t.A = Eigen::Matrix3f::Identity() - 2.0f * m * m.transpose();
    t.b = 2.0f * d * m;
    return t;
}

Map rotation(const Eigen::Vector3f& axis, const Eigen::Vector3f& foot, float angle) {
    Map t;
    t.A = Eigen::AngleAxisf(angle, axis).toRotationMatrix();
    t.b = foot - t.A * foot;
    return t;
}

Map compose(const Map& second, const Map& first) {
    Map t;
    t.A = second.A * first.A;
    t.b = second.A * first.b + second.b;
    return t;
}

struct Hypothesis {
    std::string kind;        // mirror, two mirrors, 2-fold rotation, 4-fold rotation, rotation
    std::string parameters;  // for stages.json
    std::vector<Map> copies;
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // mirror: the plane's; rotation: the axis
    Eigen::Vector3f foot = Eigen::Vector3f::Zero();    // rotation: a point of the axis
    float offset = 0.0f;                               // mirror: the plane is normal·x = offset
    double violation_share = 1.0, inferred_share = 0.0, gain = 0.0, outside_share = 0.0,
           cost = std::numeric_limits<double>::infinity();
    bool acceptable = false;
};

std::string vec_text(const Eigen::Vector3f& v) {
    return "[" + number_text(v.x()) + ", " + number_text(v.y()) + ", " + number_text(v.z()) + "]";
}

/// The pixels a single view saw an object at: its seen points' projections, each widened to the
/// points' spacing plus `margin_px`. Every part of the object, seen or hidden, projects inside it
/// unless something else hides it, and space hidden behind another object is not evidence of
/// this one: a copy that projects outside is not supported by the view.
class Silhouette {
  public:
    Silhouette(const Sensor& sensor, const std::vector<Eigen::Vector3f>& points, double spacing_m,
               int margin_px)
        : camera_from_world_(sensor.T_world_sensor.inverse()),
          intrinsics_(*sensor.intrinsics),
          width_(sensor.image_width),
          height_(sensor.image_height) {
        inside_.assign(static_cast<std::size_t>(width_) * height_, 0);
        for (const Eigen::Vector3f& p : points) {
            const Eigen::Vector3d c = camera_from_world_ * p.cast<double>();
            if (!(c.z() > 0.0)) continue;
            const int r =
                static_cast<int>(std::ceil(spacing_m * intrinsics_.fx / c.z())) + margin_px;
            const Eigen::Vector2d px = pixel(c);
            const long u0 = std::lround(px.x()), v0 = std::lround(px.y());
            for (long v = std::max(0L, v0 - r); v <= std::min<long>(height_ - 1, v0 + r); ++v)
                for (long u = std::max(0L, u0 - r); u <= std::min<long>(width_ - 1, u0 + r); ++u)
                    inside_[static_cast<std::size_t>(v) * width_ + u] = 1;
        }
    }
    /// True when `q` projects into the silhouette (a point outside the image is outside it).
    /// Called for every point of every hypothesis: the camera's inverse pose is computed once.
    bool contains(const Eigen::Vector3f& q) const {
        const Eigen::Vector3d c = camera_from_world_ * q.cast<double>();
        if (!(c.z() > 0.0)) return false;
        const Eigen::Vector2d px = pixel(c);
        const long u = std::lround(px.x()), v = std::lround(px.y());
        if (u < 0 || v < 0 || u >= static_cast<long>(width_) || v >= static_cast<long>(height_))
            return false;
        return inside_[static_cast<std::size_t>(v) * width_ + u] != 0;
    }

  private:
    /// Sensor::project's pinhole, for a point already in the camera's frame (z > 0).
    Eigen::Vector2d pixel(const Eigen::Vector3d& c) const {
        return Eigen::Vector2d(intrinsics_.fx * c.x() / c.z() + intrinsics_.cx,
                               intrinsics_.fy * c.y() / c.z() + intrinsics_.cy);
    }
    Eigen::Isometry3d camera_from_world_;
    Intrinsics intrinsics_;
    std::uint32_t width_, height_;
    std::vector<std::uint8_t> inside_;
};

class Scorer {
  public:
    Scorer(const CompleteSymmetryParams& params, const RangeBuffer& view,
           const std::optional<Plane>& support, std::vector<Eigen::Vector3f> sample,
           const Eigen::Vector3f& centroid, float spread, const Silhouette* silhouette,
           const std::atomic<bool>* cancel)
        : params_(params),
          silhouette_(silhouette),
          cancel_(cancel),
          view_(view),
          support_(support),
          sample_(std::move(sample)),
          centroid_(centroid),
          spread_(spread),
          cell_(static_cast<float>(kGainCellResolutions * params.resolution)) {
        std::vector<std::int64_t> cells;
        for (const Eigen::Vector3f& s : sample_) cells.push_back(cell_of(s));
        std::sort(cells.begin(), cells.end());
        cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
        seen_cells_ = std::max<double>(1.0, static_cast<double>(cells.size()));
        seen_cell_list_ = std::move(cells);
    }

    void score(Hypothesis& h) const {
        if (cancel_ && cancel_->load()) return;
        std::size_t violations = 0, inferred = 0, total = 0, outside = 0;
        double distance = 0.0;
        std::vector<float> protrusion;  // per copy, in scales, up to 1
        std::vector<std::int64_t> new_cells;
        const float tol = static_cast<float>(params_.tolerance);
        // A copy's protrusion into seen-empty space, in tolerances, up to 1: soft, so that a
        // plane or axis a little too near the sensor costs a little (the hard count alone would
        // let the compactness term pull it forward by up to a tolerance).
        const float scale = std::max(0.25f * tol, 1e-3f);
        for (const Map& t : h.copies) {
            for (const Eigen::Vector3f& s : sample_) {
                const Eigen::Vector3f q = t(s);
                ++total;
                distance += (q - centroid_).norm();
                protrusion.push_back(0.0f);
                if (support_) {
                    const float below = -(support_->normal.cast<float>().dot(q) +
                                          static_cast<float>(support_->offset));
                    protrusion.back() = std::clamp(below / scale, 0.0f, 1.0f);
                    if (below > tol) {
                        ++violations;
                        continue;
                    }
                }
                const float margin = view_.margin(q);
                if (std::isnan(margin) || margin < -tol) {  // unknown, or hidden: new surface
                    ++inferred;
                    if (silhouette_ && !silhouette_->contains(q)) ++outside;
                    new_cells.push_back(cell_of(q));
                    continue;
                }
                protrusion.back() =
                    std::max(protrusion.back(), std::clamp(margin / scale, 0.0f, 1.0f));
                if (margin > tol) ++violations;
            }
        }
        if (total == 0) return;
        h.violation_share = static_cast<double>(violations) / total;
        h.inferred_share = static_cast<double>(inferred) / total;
        // Gain: the distinct cells of new surface, against the seen sample's: a hypothesis that
        // completes more of the object (two mirrors against one) gains more.
        // Cells the seen sample occupies are not new, whatever a copy there was classified as.
        std::sort(new_cells.begin(), new_cells.end());
        new_cells.erase(std::unique(new_cells.begin(), new_cells.end()), new_cells.end());
        std::vector<std::int64_t> fresh;
        std::set_difference(new_cells.begin(), new_cells.end(), seen_cell_list_.begin(),
                            seen_cell_list_.end(), std::back_inserter(fresh));
        h.gain = static_cast<double>(fresh.size()) / seen_cells_;
        // The worst max_violations of the copies are left out of the protrusion (flying pixels
        // and mixed voxels at the silhouette protrude under any hypothesis).
        const auto kept = static_cast<std::size_t>(
            std::floor((1.0 - params_.max_violations) * static_cast<double>(protrusion.size())));
        std::nth_element(protrusion.begin(), protrusion.begin() + static_cast<std::ptrdiff_t>(kept),
                         protrusion.end());
        double protruding = 0.0;
        for (std::size_t i = 0; i < kept; ++i) protruding += protrusion[i];
        h.cost = kCompactnessWeight * distance / total / spread_ +
                 kViolationWeight * protruding / total - h.gain;
        h.outside_share = inferred ? static_cast<double>(outside) / inferred : 0.0;
        h.acceptable = h.violation_share <= params_.max_violations &&
                       h.inferred_share >= params_.min_inferred &&
                       h.outside_share <= params_.max_outside_silhouette;
    }

  private:
    std::int64_t cell_of(const Eigen::Vector3f& q) const {
        const auto c = [&](float v) {
            return static_cast<std::int64_t>(std::floor(v / cell_)) & 0x1FFFFF;
        };
        return (c(q.x()) << 42) | (c(q.y()) << 21) | c(q.z());
    }
    const CompleteSymmetryParams& params_;
    const Silhouette* silhouette_;
    const std::atomic<bool>* cancel_;
    const RangeBuffer& view_;
    const std::optional<Plane>& support_;
    std::vector<Eigen::Vector3f> sample_;
    Eigen::Vector3f centroid_;
    float spread_;
    float cell_;
    double seen_cells_ = 1.0;
    std::vector<std::int64_t> seen_cell_list_;  // sorted
};

/// The best of `hs` (scored in parallel), or nullptr when none is acceptable.
const Hypothesis* best_of(std::vector<Hypothesis>& hs, const Scorer& scorer) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hs.size(), 8), [&](const auto& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) scorer.score(hs[i]);
    });
    const Hypothesis* best = nullptr;
    for (const Hypothesis& h : hs)
        if (h.acceptable && (best == nullptr || h.cost < best->cost)) best = &h;
    return best;
}

/// Where to search finer after a coarse grid: its best acceptable hypothesis, else the one with
/// the fewest violations among those that infer enough (a coarse step can miss the object's own
/// plane or axis by enough to put copies in seen-empty space), else none.
const Hypothesis* seed_of(const std::vector<Hypothesis>& hs, const CompleteSymmetryParams& params) {
    const Hypothesis* best = nullptr;
    for (const Hypothesis& h : hs)
        if (h.acceptable && (best == nullptr || h.cost < best->cost)) best = &h;
    if (best) return best;
    for (const Hypothesis& h : hs) {
        if (h.inferred_share < params.min_inferred) continue;
        if (best == nullptr || h.violation_share < best->violation_share ||
            (h.violation_share == best->violation_share && h.cost < best->cost))
            best = &h;
    }
    return best;
}

/// Unit vectors spread over the hemisphere n·up >= 0 (a Fibonacci lattice), about `count`.
std::vector<Eigen::Vector3f> hemisphere(int count) {
    std::vector<Eigen::Vector3f> out;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < count; ++i) {
        const double z = 1.0 - (i + 0.5) / count;  // (0, 1]
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        out.emplace_back(static_cast<float>(r * std::cos(golden * i)),
                         static_cast<float>(r * std::sin(golden * i)), static_cast<float>(z));
    }
    return out;
}

/// Offsets d of the planes m·x = d across the points' extent along m, every `step`.
std::vector<float> offsets(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& m,
                           double step) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (const Eigen::Vector3f& p : points) {
        lo = std::min(lo, m.dot(p));
        hi = std::max(hi, m.dot(p));
    }
    std::vector<float> out;
    for (double d = lo; d <= hi + 1e-9; d += step) out.push_back(static_cast<float>(d));
    return out;
}

Hypothesis mirror_hypothesis(const Eigen::Vector3f& m, float d) {
    Hypothesis h;
    h.kind = "mirror";
    h.parameters = "normal " + vec_text(m) + ", offset " + number_text(d);
    h.copies = {mirror(m, d)};
    h.normal = m;
    h.offset = d;
    return h;
}

Hypothesis rotation_hypothesis(const Eigen::Vector3f& axis, const Eigen::Vector3f& foot, int fold,
                               int copies) {
    Hypothesis h;
    h.kind = fold == 0 ? "rotation" : std::to_string(fold) + "-fold rotation";
    h.parameters = "axis " + vec_text(axis) + " through " + vec_text(foot);
    h.normal = axis;
    h.foot = foot;
    const int n = fold == 0 ? copies : fold;
    for (int j = 1; j < n; ++j)
        h.copies.push_back(rotation(axis, foot, static_cast<float>(2.0 * M_PI * j / n)));
    return h;
}

}  // namespace

void CompleteSymmetryParams::validate() const {
    if (kind != "auto" && kind != "mirror" && kind != "rotational")
        throw InputError(kStage, "kind = \"" + kind + "\" must be auto, mirror or rotational");
    if (!(angle_step_deg > 0.0 && angle_step_deg <= 45.0))
        throw InputError(kStage,
                         "angle_step_deg = " + number_text(angle_step_deg) + " must be in (0, 45]");
    if (!(resolution > 0.0) || !std::isfinite(resolution))
        throw InputError(kStage,
                         "resolution = " + number_text(resolution) + " must be > 0 (metres)");
    if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
        throw InputError(kStage,
                         "tolerance = " + number_text(tolerance) + " must be >= 0 (metres)");
    if (!(max_violations >= 0.0 && max_violations < 1.0))
        throw InputError(kStage,
                         "max_violations = " + number_text(max_violations) + " must be in [0, 1)");
    if (!(min_inferred > 0.0 && min_inferred <= 1.0))
        throw InputError(kStage,
                         "min_inferred = " + number_text(min_inferred) + " must be in (0, 1]");
    if (!(max_inferred_share > 0.0 && max_inferred_share <= 1.0))
        throw InputError(kStage, "max_inferred_share = " + number_text(max_inferred_share) +
                                     " must be in (0, 1]");
    if (!(max_outside_silhouette >= 0.0 && max_outside_silhouette <= 1.0))
        throw InputError(kStage, "max_outside_silhouette = " + number_text(max_outside_silhouette) +
                                     " must be in [0, 1]");
    if (silhouette_margin_px < 0)
        throw InputError(kStage, "silhouette_margin_px = " + std::to_string(silhouette_margin_px) +
                                     " must be >= 0");
    if (evaluation_points < 16)
        throw InputError(
            kStage, "evaluation_points = " + std::to_string(evaluation_points) + " must be >= 16");
    if (!(bin_deg > 0.0 && bin_deg <= 5.0))
        throw InputError(kStage, "bin_deg = " + number_text(bin_deg) + " must be in (0, 5]");
}

StageContract CompleteSymmetry::contract() const {
    StageContract c;
    c.needs = kFieldNormals | kFieldInwardNormals | kFieldSensors;
    return c;
}

CompleteSymmetry::CompleteSymmetry(const Params& params) : params_(params) { params_.validate(); }

StageOutput CompleteSymmetry::compute(const Cloud& in, PipelineContext& context,
                                      StageReport& report) const {
    if (!in.has_normals() || !in.normals_inward)
        throw InputError(kStage, "needs inward normals: run orient_normals first");
    if (!in.has_sensors()) throw InputError(kStage, "needs the sensor that saw the points");
    const auto leave = [&](const std::string& why) {
        report.add("completed", 0);
        report.note("reason", why);
        report.note("summary", "no symmetric completion: " + why);
        std::vector<std::uint32_t> all(in.size());
        for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
        return StageOutput::selection(std::move(all));
    };
    if (in.sensors.size() != 1)
        return leave("not a single view (" + std::to_string(in.sensors.size()) +
                     " sensors): left as it was");
    if (in.size() < 16) return leave("fewer than 16 points: left as it was");
    const Sensor& sensor = in.sensors[0];

    // What the sensor saw: its depth image, else the scene's points, else the cloud's.
    RangeBuffer view(sensor.T_world_sensor, params_.bin_deg);
    bool from_image = false;
    for (const DepthImage& image : context.depth_images) {
        if (image.sensor == 0 && sensor.intrinsics) {
            view.add_depth_image(image, *sensor.intrinsics);
            from_image = true;
        }
    }
    if (!from_image) {
        for (const Eigen::Vector3f& p :
             context.dense_positions.empty() ? in.positions : context.dense_positions)
            view.add(p);
    }
    report.add("view_from_depth_image", from_image ? 1 : 0);

    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    for (const Eigen::Vector3f& p : in.positions) centroid += p;
    centroid /= static_cast<float>(in.size());
    float spread = 0.0f;
    for (const Eigen::Vector3f& p : in.positions) spread += (p - centroid).norm();
    spread = std::max(spread / static_cast<float>(in.size()), 1e-6f);
    std::vector<Eigen::Vector3f> sample;
    const std::size_t stride =
        std::max<std::size_t>(1, in.size() / static_cast<std::size_t>(params_.evaluation_points));
    for (std::size_t i = 0; i < in.size(); i += stride) sample.push_back(in.positions[i]);
    const double spacing = median_spacing(in.positions);
    std::optional<Silhouette> silhouette;
    if (from_image && params_.max_outside_silhouette < 1.0)
        silhouette.emplace(sensor, in.positions, spacing, params_.silhouette_margin_px);
    const Scorer scorer(params_, view, context.support_plane, sample, centroid, spread,
                        silhouette ? &*silhouette : nullptr, context.cancel);

    const bool mirrors = params_.kind != "rotational", rotations = params_.kind != "mirror";
    const float step = static_cast<float>(params_.angle_step_deg * M_PI / 180.0);
    std::size_t tried = 0;
    std::optional<Hypothesis> best;
    // The acceptable hypotheses of lowest cost: when the best would infer more than the view
    // supports (max_inferred_share), the next is tried.
    std::vector<Hypothesis> runners_up;
    const auto consider = [&](std::vector<Hypothesis>& hs) {
        tried += hs.size();
        const Hypothesis* b = best_of(hs, scorer);
        if (b && (!best || b->cost < best->cost)) best = *b;
        for (const Hypothesis& h : hs)
            if (h.acceptable) runners_up.push_back(h);
        std::sort(runners_up.begin(), runners_up.end(),
                  [](const Hypothesis& a, const Hypothesis& c) { return a.cost < c.cost; });
        // One per kind, the best of each: variants of one plane differ by a step only.
        std::vector<Hypothesis> distinct;
        for (Hypothesis& h : runners_up) {
            bool seen = false;
            for (const Hypothesis& d : distinct) seen = seen || d.kind == h.kind;
            if (!seen) distinct.push_back(std::move(h));
        }
        runners_up = std::move(distinct);
    };

    if (context.support_plane) {
        const Eigen::Vector3f u = context.support_plane->normal.cast<float>().normalized();
        const Eigen::Vector3f e1 = u.unitOrthogonal(), e2 = u.cross(e1);
        if (mirrors) {
            std::vector<Hypothesis> hs;
            std::vector<float> angle_of;
            for (float phi = 0.0f; phi < static_cast<float>(M_PI) - 1e-6f; phi += step) {
                const Eigen::Vector3f m = std::cos(phi) * e1 + std::sin(phi) * e2;
                for (const float d : offsets(in.positions, m, params_.resolution)) {
                    hs.push_back(mirror_hypothesis(m, d));
                    angle_of.push_back(phi);
                }
            }
            consider(hs);
            // Finer around the coarse seed: a plane off by δ puts the copies 2δ off.
            if (const Hypothesis* seed = seed_of(hs, params_)) {
                const float phi0 = angle_of[static_cast<std::size_t>(seed - hs.data())];
                const float d0 = seed->offset;
                const float r = static_cast<float>(params_.resolution);
                std::vector<Hypothesis> fine;
                for (int a = -kFineSteps; a <= kFineSteps; ++a) {
                    const float phi = phi0 + a * step / kFineSteps;
                    const Eigen::Vector3f m = std::cos(phi) * e1 + std::sin(phi) * e2;
                    for (int b = -kFineSteps; b <= kFineSteps; ++b)
                        fine.push_back(mirror_hypothesis(m, d0 + b * r / kFineSteps));
                }
                consider(fine);
            }
            // Two perpendicular planes, around the best single plane's orientation.
            if (best) {
                const Eigen::Vector3f m1 = best->normal;
                const float d1 = best->offset;
                const Eigen::Vector3f m2 = u.cross(m1).normalized();
                std::vector<Hypothesis> pairs;
                for (const float d2 : offsets(in.positions, m2, params_.resolution)) {
                    Hypothesis h;
                    h.kind = "two mirrors";
                    h.parameters = "normals " + vec_text(m1) + " and " + vec_text(m2) +
                                   ", offsets " + number_text(d1) + " and " + number_text(d2);
                    const Map a = mirror(m1, d1), b = mirror(m2, d2);
                    h.copies = {a, b, compose(a, b)};
                    pairs.push_back(std::move(h));
                }
                consider(pairs);
            }
        }
        if (rotations) {
            // The axis's foot over the points' extent in the plane, widened by half of it.
            float lo1 = std::numeric_limits<float>::infinity(), hi1 = -lo1, lo2 = lo1, hi2 = -lo1;
            for (const Eigen::Vector3f& p : in.positions) {
                lo1 = std::min(lo1, e1.dot(p));
                hi1 = std::max(hi1, e1.dot(p));
                lo2 = std::min(lo2, e2.dot(p));
                hi2 = std::max(hi2, e2.dot(p));
            }
            const float w1 = 0.5f * (hi1 - lo1), w2 = 0.5f * (hi2 - lo2);
            const float height = u.dot(centroid);
            const auto grid = [&](float c1, float c2, float half1, float half2, float s) {
                std::vector<Hypothesis> hs;
                for (float a = c1 - half1; a <= c1 + half1 + 1e-6f; a += s)
                    for (float b = c2 - half2; b <= c2 + half2 + 1e-6f; b += s) {
                        const Eigen::Vector3f foot = a * e1 + b * e2 + height * u;
                        for (const int fold : {2, 4, 0})
                            hs.push_back(rotation_hypothesis(u, foot, fold, kSweepCopies));
                    }
                return hs;
            };
            const float coarse = static_cast<float>(kCoarseAxisSteps * params_.resolution);
            std::vector<Hypothesis> hs = grid(0.5f * (lo1 + hi1), 0.5f * (lo2 + hi2),
                                              w1 + 0.5f * w1, w2 + 0.5f * w2, coarse);
            consider(hs);
            // Finer around the coarse seed's foot, twice: an axis off by δ puts copies up to 2δ
            // off.
            float half = coarse, s = static_cast<float>(params_.resolution);
            for (int level = 0; level < 2; ++level, half = s, s /= kFineSteps) {
                const Hypothesis* seed = seed_of(hs, params_);
                if (!seed) break;
                const Eigen::Vector3f foot = seed->foot;
                hs = grid(e1.dot(foot), e2.dot(foot), half, half, s);
                consider(hs);
            }
        }
    } else if (mirrors) {
        std::vector<Hypothesis> hs;
        const int count = static_cast<int>(std::ceil(2.0 * M_PI / (step * step)));
        for (const Eigen::Vector3f& m : hemisphere(count))
            for (const float d : offsets(in.positions, m, params_.resolution))
                hs.push_back(mirror_hypothesis(m, d));
        consider(hs);
    }
    report.add("hypotheses", static_cast<double>(tried));
    if (context.cancel && context.cancel->load()) throw InputError("interrupted", "stopped");
    if (!best)
        return leave("no symmetric completion explains this view: each of " +
                     std::to_string(tried) + " hypotheses put more than " +
                     number_text(100.0 * params_.max_violations) +
                     "% of its copies in space the sensor saw as empty or under the support, or "
                     "fewer than " +
                     number_text(100.0 * params_.min_inferred) +
                     "% on surface it could not see, or more than " +
                     number_text(100.0 * params_.max_outside_silhouette) +
                     "% of its new surface outside the object's silhouette in the image (hidden "
                     "behind something else, which the view does not support)");

    // The completed cloud: the seen points, then each copy that lands on new surface, thinned to
    // the seen points' spacing (a rotation makes dozens of copies of each seen point, and
    // `sample` would draw nearly all its points from guesses).
    const double cell = std::max(kThinningSpacings * spacing, 1e-4);
    const float tol = static_cast<float>(params_.tolerance);
    const auto key = [&](const Eigen::Vector3f& q) {
        const auto c = [&](float v) {
            return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / cell)) &
                                              0x1FFFFF);
        };
        return (c(q.x()) << 42) | (c(q.y()) << 21) | c(q.z());
    };
    std::size_t inferred = 0, thinned = 0;
    const auto complete = [&](Hypothesis& h) {
        // The full rotation completes with finer copies than it was scored on.
        if (h.kind == "rotation")
            h.copies = rotation_hypothesis(h.normal, h.foot, 0, kFinalSweepCopies).copies;
        Cloud out = in;
        out.add_field("observed", 1.0f);  // keeps the values of an existing field
        inferred = 0;
        thinned = 0;
        std::unordered_set<std::uint64_t> occupied;
        for (const Eigen::Vector3f& p : in.positions) occupied.insert(key(p));
        for (const Map& t : h.copies) {
            for (std::size_t i = 0; i < in.size(); ++i) {
                const Eigen::Vector3f q = t(in.positions[i]);
                if (context.support_plane &&
                    context.support_plane->normal.cast<float>().dot(q) +
                            static_cast<float>(context.support_plane->offset) <
                        -tol)
                    continue;
                const RangeBuffer::Seen seen = view.classify(q, tol);
                if (seen == RangeBuffer::Seen::kSeenThrough ||
                    seen == RangeBuffer::Seen::kOnSurface)
                    continue;
                if (!occupied.insert(key(q)).second) {
                    ++thinned;
                    continue;
                }
                out.positions.push_back(q);
                out.normals.push_back((t.A * in.normals[i]).normalized());
                if (!out.sensor_ids.empty()) out.sensor_ids.push_back(in.sensor_ids[i]);
                for (PointField& f : out.fields) {
                    if (f.name == "observed") continue;
                    f.values.push_back(f.values[i]);
                }
                ++inferred;
            }
        }
        out.field("observed")->resize(out.size(), 0.0f);  // the inferred points
        return out;
    };
    Cloud out;
    double share = 1.0;
    std::string refused;
    for (Hypothesis& h : runners_up) {
        out = complete(h);
        share = static_cast<double>(inferred) / static_cast<double>(out.size());
        if (share <= params_.max_inferred_share) {
            best = h;
            break;
        }
        refused += (refused.empty() ? "" : "; ") + h.kind + " would infer " +
                   number_text(std::round(1000.0 * share) / 10.0) + "%";
        share = 1.0;
    }
    if (share > params_.max_inferred_share)
        return leave(
            "every acceptable hypothesis would infer more of the object than one view "
            "supports (max_inferred_share = " +
            number_text(100.0 * params_.max_inferred_share) + "%): " + refused);
    report.add("thinned_points", static_cast<double>(thinned));
    report.add("inferred_point_share", share);
    report.add("outside_silhouette_share", best->outside_share);
    if (!refused.empty()) report.note("refused", refused);
    report.add("completed", 1);
    report.add("inferred_points", static_cast<double>(inferred));
    report.add("violation_share", best->violation_share);
    report.add("inferred_share", best->inferred_share);
    report.add("gain", best->gain);
    report.add("score", best->cost);
    report.note("symmetry", best->kind);
    report.note(best->kind.find("rotation") != std::string::npos ? "axis" : "plane",
                best->parameters);
    report.note("summary", "completed by " + best->kind + " (" + best->parameters +
                               "): " + std::to_string(inferred) + " inferred points");
    return StageOutput::new_cloud(std::move(out));
}

}  // namespace fcgrasp
