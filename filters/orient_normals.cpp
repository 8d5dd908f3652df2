#include "filters/orient_normals.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "geometry/knn_tree.hpp"
#include "geometry/number_text.hpp"
#include "geometry/orientation_graph.hpp"
#include "geometry/raycast_scene.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "io/mesh_file.hpp"

namespace fcgrasp {

namespace {

constexpr const char* kStage = OrientNormals::kName;
constexpr int kSpacingNeighbours = 8;
// Hits within this many disc radii of the point belong to its own patch of skin, and hits closer
// than this (in t) to the previous hit belong to the same crossing of overlapping discs.
constexpr double kOwnSkinRadii = 1.0;
constexpr double kMergeRadii = 1.0;
constexpr std::size_t kMaxHitsPerRay = 1000;
constexpr double kMaxSpacings = 3.0;
// The viewpoint's evidence fades to 0 within this angle of a normal perpendicular to the line of
// sight (and so does method viewpoint's confidence).
constexpr double kGrazingDeg = kSensorGrazingDeg;
// Points below this confidence are counted as doubtful: grasp.min_orientation_confidence's
// default, so the count says how many points the grasp filter will set aside.
constexpr float kDoubtful = static_cast<float>(HandParams::kDefaultMinOrientationConfidence);

// SplitMix64 (Steele et al., OOPSLA 2014): a portable, seedable stream, so the jitter is the same
// on every standard library.
class SplitMix64 {
  public:
    explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1).
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  private:
    std::uint64_t state_;
};

/// A direction uniform on the spherical cap of half angle `half_angle_rad` about unit `axis`.
Eigen::Vector3d sample_cone(const Eigen::Vector3d& axis, double half_angle_rad, SplitMix64& rng) {
    const double cos_theta = 1.0 - rng.uniform() * (1.0 - std::cos(half_angle_rad));
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - cos_theta * cos_theta));
    const double phi = 2.0 * M_PI * rng.uniform();
    const Eigen::Vector3d u = axis.unitOrthogonal();
    const Eigen::Vector3d v = axis.cross(u);
    return cos_theta * axis + sin_theta * (std::cos(phi) * u + std::sin(phi) * v);
}

struct Neighbours {
    std::vector<std::vector<std::uint32_t>> indices;  ///< k nearest, self excluded
    std::vector<double> mean_distance_m;              ///< mean distance to them
};

Neighbours nearest_neighbours(const std::vector<Eigen::Vector3f>& positions, int k) {
    const KnnTree tree(positions);
    const std::size_t wanted = std::min<std::size_t>(k + 1, positions.size());
    Neighbours result;
    result.indices.resize(positions.size());
    result.mean_distance_m.resize(positions.size());
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, positions.size(), 256), [&](const auto& range) {
            std::vector<KnnTree::Neighbour> found;
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                tree.nearest_sorted(positions[i], wanted, found);
                double sum = 0.0;
                for (const auto& [d2, index] : found) {
                    if (index == i) continue;
                    if (static_cast<int>(result.indices[i].size()) == k) break;
                    result.indices[i].push_back(index);
                    sum += static_cast<double>((positions[index] - positions[i]).norm());
                }
                result.mean_distance_m[i] =
                    result.indices[i].empty() ? 0.0
                                              : sum / static_cast<double>(result.indices[i].size());
            }
        });
    return result;
}

/// Skin crossings along origin + t·direction beyond the point's own patch of skin.
int crossings_beyond_own_skin(const RaycastScene& scene, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction, double own_skin_m, double merge_m) {
    int crossings = 0;
    double last_t = -std::numeric_limits<double>::infinity();
    bool in_own_skin = false;
    for (const RayHit& hit : scene.cast_all(
             origin, direction, 0.0, std::numeric_limits<double>::infinity(), kMaxHitsPerRay)) {
        if (hit.t - last_t > merge_m) {
            // A new crossing; one that starts next to the point is the point's own surface.
            in_own_skin = hit.t < own_skin_m;
            if (!in_own_skin) ++crossings;
        }
        last_t = hit.t;
    }
    return crossings;
}

/// True when normal n at p faces the sensor at `origin`: then the inward normal is -n.
bool faces_sensor(const Eigen::Vector3f& n, const Eigen::Vector3f& p,
                  const Eigen::Vector3f& origin) {
    return n.dot(p - origin) < 0.0f;
}

/// True when n at p faces the sensor at `origin` by more than the grazing margin
/// (kSensorGrazingDeg): nearer to grazing, noise in an estimated normal decides the test.
bool faces_sensor_clearly(const Eigen::Vector3f& n, const Eigen::Vector3f& p,
                          const Eigen::Vector3f& origin) {
    const float c = n.normalized().dot((p - origin).normalized());
    return c < -static_cast<float>(std::sin(kSensorGrazingDeg * M_PI / 180.0));
}

std::vector<Eigen::Vector3f> sensor_origins(const Cloud& in) {
    std::vector<Eigen::Vector3f> origins;
    for (const Sensor& s : in.sensors) origins.push_back(s.origin().cast<float>());
    return origins;
}

void orient_viewpoint(const Cloud& in, std::vector<Eigen::Vector3f>& normals,
                      std::vector<float>& confidence, StageReport& report) {
    if (!in.has_sensors()) {
        throw InputError(kStage,
                         "method viewpoint needs the sensor position of each point; this source "
                         "has none: use method raycast");
    }
    const std::vector<Eigen::Vector3f> origins = sensor_origins(in);
    const float full = static_cast<float>(std::sin(kGrazingDeg * M_PI / 180.0));
    std::size_t flipped = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const Eigen::Vector3f& o = origins[in.sensor_ids.empty() ? 0 : in.sensor_ids[i]];
        if (faces_sensor(normals[i], in.positions[i], o)) {
            normals[i] = -normals[i];
            ++flipped;
        }
        const float c = std::abs(normals[i].normalized().dot((in.positions[i] - o).normalized()));
        confidence[i] = std::isfinite(c) ? std::min(1.0f, c / full) : 0.0f;
    }
    report.add("flipped", static_cast<double>(flipped));
}

/// Per point, the evidence of the ray votes that its given normal is inward, in [−1, 1]: the
/// share of the rays along +n that see the inside (an odd crossing count) minus the share along
/// −n that do. 0 when both sides agree (both escape, as on open clouds, or both see walls).
std::vector<float> ray_votes(const OrientNormalsParams& params, const Cloud& out,
                             const std::vector<Eigen::Vector3f>& normals,
                             const Neighbours& neighbours) {
    const std::size_t n = out.size();
    // Coincident points have no spacing of their own; they borrow the cloud's median.
    std::vector<double> sorted = neighbours.mean_distance_m;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2),
                     sorted.end());
    const double median_spacing = sorted[n / 2];
    if (!(median_spacing > 0.0)) {
        throw InputError(kStage,
                         "method " + params.method + ": the points coincide (median spacing 0)");
    }
    // A stray point far from the surface has a large spacing, and its disc, left that large,
    // would flip the parity of every ray through it; so no disc is wider than kMaxSpacings
    // median spacings.
    std::vector<double> radii(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double spacing =
            neighbours.mean_distance_m[i] > 0.0 ? neighbours.mean_distance_m[i] : median_spacing;
        radii[i] = params.disc_radius_scale * std::min(spacing, kMaxSpacings * median_spacing);
    }

    RaycastScene scene;
    scene.add_discs(out.positions, normals, radii);
    scene.commit();

    std::vector<float> votes(n, 0.0f);
    const double half_angle_rad = params.jitter_deg * M_PI / 180.0;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            SplitMix64 rng(params.seed ^ (0xD1B54A32D192ED03ull * (i + 1)));
            const Eigen::Vector3d axis = normals[i].cast<double>().normalized();
            const Eigen::Vector3d origin = out.positions[i].cast<double>();
            int inside_votes[2] = {0, 0};  // along +n, along -n
            for (int side = 0; side < 2; ++side) {
                const Eigen::Vector3d side_axis = side == 0 ? axis : Eigen::Vector3d(-axis);
                for (int r = 0; r < params.rays; ++r) {
                    const Eigen::Vector3d direction = sample_cone(side_axis, half_angle_rad, rng);
                    const int crossings = crossings_beyond_own_skin(
                        scene, origin, direction, kOwnSkinRadii * radii[i], kMergeRadii * radii[i]);
                    if (crossings % 2 == 1) ++inside_votes[side];
                }
            }
            votes[i] = static_cast<float>(inside_votes[0] - inside_votes[1]) /
                       static_cast<float>(params.rays);
        }
    });
    return votes;
}

/// Per observed point whose sensor position is known, the viewpoint's evidence that its given
/// normal is inward (a seen surface faces its sensor, so the inward normal points away from it):
/// ±1, weakened towards 0 within kGrazingDeg of a normal perpendicular to the line of sight,
/// where noise in the normal can flip the test. 0 elsewhere.
std::vector<float> viewpoint_evidence(const Cloud& in,
                                      const std::vector<Eigen::Vector3f>& normals) {
    std::vector<float> evidence(in.size(), 0.0f);
    if (!in.has_sensors()) return evidence;
    const std::vector<float>* observed = in.field("observed");
    const float full = static_cast<float>(std::sin(kGrazingDeg * M_PI / 180.0));
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (observed && (*observed)[i] < 0.5f) continue;
        if (!in.sensor_of(i).position_known) continue;
        const Eigen::Vector3f ray =
            (in.positions[i] - in.sensor_of(i).origin().cast<float>()).normalized();
        const float c = normals[i].normalized().dot(ray);  // > 0: points away from the sensor
        if (!std::isfinite(c)) continue;
        evidence[i] = std::clamp(c / full, -1.0f, 1.0f);
    }
    return evidence;
}

/// raycast and consistent: the evidence (ray votes plus the viewpoint where it is known), then
/// the signs decided jointly over the k-NN graph (geometry/orientation_graph.hpp).
void orient_by_evidence(const OrientNormalsParams& params, const Cloud& out,
                        std::vector<Eigen::Vector3f>& normals, std::vector<float>& confidence,
                        StageReport& report) {
    const std::size_t n = out.size();
    if (n < 2) {
        throw InputError(kStage, "method " + params.method +
                                     " needs at least 2 points; the cloud has " +
                                     std::to_string(n));
    }
    std::vector<float> evidence = viewpoint_evidence(out, normals);
    const bool has_viewpoint =
        std::any_of(evidence.begin(), evidence.end(), [](float e) { return e != 0.0f; });
    // consistent takes its signs from the viewpoint alone when it has one (the classic method).
    if (params.method == "raycast" || !has_viewpoint) {
        const Neighbours neighbours = nearest_neighbours(out.positions, kSpacingNeighbours);
        const std::vector<float> votes = ray_votes(params, out, normals, neighbours);
        for (std::size_t i = 0; i < n; ++i) evidence[i] += votes[i];
    }
    OrientationGraphParams graph;
    graph.k = params.k;
    graph.smoothness =
        params.method == "consistent" ? OrientationGraphParams::kConsistent : params.smoothness;
    const OrientationGraphResult decided = orient_by_graph(out.positions, normals, evidence, graph);

    std::size_t flipped = 0, by_evidence = 0, by_propagation = 0, overruled = 0, undecided = 0,
                doubtful = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const int s = decided.sign[i];
        confidence[i] = decided.confidence[i];
        if (s == 0) {
            ++undecided;
        } else if (evidence[i] * static_cast<float>(s) > 0.0f) {
            ++by_evidence;
        } else {
            ++by_propagation;
            overruled += evidence[i] != 0.0f;
        }
        doubtful += confidence[i] < kDoubtful;
        if (s < 0) {
            normals[i] = -normals[i];
            ++flipped;
        }
    }
    report.add("flipped", static_cast<double>(flipped));
    report.add("decided_by_votes", static_cast<double>(by_evidence));
    report.add("decided_by_propagation", static_cast<double>(by_propagation));
    report.add("votes_overruled", static_cast<double>(overruled));
    report.add("undecided", static_cast<double>(undecided));
    report.add("doubtful", static_cast<double>(doubtful));
    report.add("components", static_cast<double>(decided.trees));
    report.add("components_without_evidence", static_cast<double>(decided.trees_without_evidence));
    report.add("broken_edges", static_cast<double>(decided.broken_edges));
}

void orient_mesh(const TriangleMesh& mesh, const Cloud& out, std::vector<Eigen::Vector3f>& normals,
                 std::vector<float>& confidence, StageReport& report) {
    const double volume = mesh.signed_volume();
    // Face normals (v1 − v0) × (v2 − v0) point outward when the signed volume is positive.
    const double inward_sign = volume > 0.0 ? -1.0 : 1.0;

    RaycastScene scene;
    scene.add_triangles(mesh.vertices, mesh.faces);
    scene.commit();

    Eigen::Vector3d lo = mesh.vertices.front(), hi = mesh.vertices.front();
    for (const Eigen::Vector3d& v : mesh.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    // Rays start this far behind the point so that a point lying on its face still hits it.
    const double back_off_m = 1e-3 * (hi - lo).norm();

    std::vector<Eigen::Vector3d> centroids;
    centroids.reserve(mesh.faces.size());
    for (const auto& face : mesh.faces) {
        centroids.push_back(
            (mesh.vertices[face[0]] + mesh.vertices[face[1]] + mesh.vertices[face[2]]) / 3.0);
    }

    const std::size_t n = out.size();
    std::vector<char> flip(n, 0), by_centroid(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& range) {
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            const Eigen::Vector3d p = out.positions[i].cast<double>();
            const Eigen::Vector3d axis = normals[i].cast<double>().normalized();
            const RayHit forward = scene.cast(p - back_off_m * axis, axis);
            const RayHit backward = scene.cast(p + back_off_m * axis, -axis);
            Eigen::Vector3d face_normal;
            if (forward.hit() || backward.hit()) {
                const bool use_forward =
                    forward.hit() && (!backward.hit() || std::abs(forward.t - back_off_m) <=
                                                             std::abs(backward.t - back_off_m));
                face_normal = use_forward ? forward.normal : backward.normal;
            } else {
                std::size_t best = 0;
                double best_d2 = std::numeric_limits<double>::infinity();
                for (std::size_t f = 0; f < centroids.size(); ++f) {
                    const double d2 = (centroids[f] - p).squaredNorm();
                    if (d2 < best_d2) {
                        best_d2 = d2;
                        best = f;
                    }
                }
                const auto& face = mesh.faces[best];
                face_normal = (mesh.vertices[face[1]] - mesh.vertices[face[0]])
                                  .cross(mesh.vertices[face[2]] - mesh.vertices[face[0]]);
                by_centroid[i] = 1;
            }
            flip[i] = axis.dot(inward_sign * face_normal) < 0.0 ? 1 : 0;
        }
    });
    std::size_t flipped = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (flip[i]) {
            normals[i] = -normals[i];
            ++flipped;
        }
        // A face the ±n rays found is certain; the nearest centroid is a guess.
        confidence[i] = by_centroid[i] ? 0.0f : 1.0f;
    }
    report.add("flipped", static_cast<double>(flipped));
    report.add("nearest_centroid",
               static_cast<double>(std::count(by_centroid.begin(), by_centroid.end(), 1)));
}

}  // namespace

void OrientNormalsParams::validate() const {
    if (method != "raycast" && method != "consistent" && method != "viewpoint" &&
        method != "mesh") {
        throw InputError(
            kStage, "method = \"" + method + "\" must be raycast, consistent, viewpoint or mesh");
    }
    if (k < 1 || k > 256) {
        throw InputError(kStage, "k = " + std::to_string(k) + " must be in [1, 256]");
    }
    if (!(smoothness > 0.0) || !std::isfinite(smoothness)) {
        throw InputError(kStage, "smoothness = " + number_text(smoothness) + " must be > 0");
    }
    if (rays < 1 || rays % 2 == 0) {
        throw InputError(kStage, "rays = " + std::to_string(rays) + " must be odd and >= 1");
    }
    if (!(jitter_deg >= 0.0 && jitter_deg < 90.0)) {
        throw InputError(kStage, "jitter_deg = " + number_text(jitter_deg) + " must be in [0, 90)");
    }
    if (!(disc_radius_scale > 0.0) || !std::isfinite(disc_radius_scale)) {
        throw InputError(kStage,
                         "disc_radius_scale = " + number_text(disc_radius_scale) + " must be > 0");
    }
    if (mesh_units != "m" && mesh_units != "mm") {
        throw InputError(kStage, "mesh_units = \"" + mesh_units + "\" must be m or mm");
    }
    if (method == "mesh" && mesh.empty()) {
        throw InputError(kStage, "method mesh needs mesh = <path to a PLY/OBJ/STL file>");
    }
}

StageContract OrientNormals::contract() const {
    StageContract contract;
    contract.needs = kFieldNormals | (params_.method == "viewpoint" ? kFieldSensors : 0u);
    contract.makes = kFieldInwardNormals;
    return contract;
}

OrientNormals::OrientNormals(const Params& params) : params_(params) {
    params_.validate();
    if (params_.method == "mesh") {
        // Loaded when the pipeline is built, so a bad mesh is reported before any data is read.
        auto mesh = std::make_shared<TriangleMesh>(
            load_mesh(params_.mesh, params_.mesh_units == "mm" ? 0.001 : 1.0));
        if (!(std::abs(mesh->signed_volume()) > 0.0)) {
            throw InputError(kStage, "mesh " + params_.mesh +
                                         " has zero signed volume; it must be a closed surface");
        }
        mesh_ = std::move(mesh);
    }
}

StageOutput OrientNormals::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    if (!in.has_normals()) {
        throw InputError(kStage, "the cloud has no normals: estimate them first");
    }
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (!in.normals[i].allFinite() || !(in.normals[i].squaredNorm() > 0.0f)) {
            throw InputError(kStage, "normal " + std::to_string(i) + " is zero or not finite");
        }
    }
    std::vector<Eigen::Vector3f> normals = in.normals;
    std::vector<float> confidence(in.size(), 0.0f);
    if (params_.method == "viewpoint") {
        orient_viewpoint(in, normals, confidence, report);
    } else if (params_.method == "mesh") {
        orient_mesh(*mesh_, in, normals, confidence, report);
    } else {
        orient_by_evidence(params_, in, normals, confidence, report);
    }
    // Whatever the method, a surface a sensor saw faces that sensor, so the inward normal of an
    // observed point points away from it; a method that says otherwise is overruled, and the
    // point's confidence is 0 (its neighbours or its mesh said otherwise).
    if (params_.method != "viewpoint") {
        std::size_t turned = 0;
        if (in.has_sensors()) {
            const std::vector<Eigen::Vector3f> origins = sensor_origins(in);
            const std::vector<float>* observed = in.field("observed");
            for (std::size_t i = 0; i < in.size(); ++i) {
                if (observed && (*observed)[i] < 0.5f) continue;
                if (!in.sensor_of(i).position_known) continue;
                const Eigen::Vector3f& o = origins[in.sensor_ids.empty() ? 0 : in.sensor_ids[i]];
                if (faces_sensor_clearly(normals[i], in.positions[i], o)) {
                    normals[i] = -normals[i];
                    confidence[i] = 0.0f;
                    ++turned;
                }
            }
        }
        report.add("turned_away_from_sensor", static_cast<double>(turned));
    }
    StageOutput output = StageOutput::new_normals(std::move(normals), true);
    output.fields.push_back({kOrientationConfidenceField, std::move(confidence)});
    return output;
}

}  // namespace fcgrasp
