#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "filters/orient_normals.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

constexpr int kCount = 1500;
constexpr double kNoiseM = 0.3e-3;

std::string data_path(const std::string& relative) {
    return std::string(FCGRASP_SOURCE_DIR) + "/" + relative;
}

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
    std::normal_distribution<double> normal(0.0, 1.0);
    return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

/// The points of `surface` (inward normals) that face `sensor`: what a camera there sees.
SurfacePoints visible_from(const SurfacePoints& surface, const Eigen::Vector3d& sensor) {
    SurfacePoints visible;
    for (std::size_t i = 0; i < surface.size(); ++i) {
        if ((sensor - surface.positions[i]).dot(-surface.normals[i]) <= 0.0) continue;
        visible.positions.push_back(surface.positions[i]);
        visible.normals.push_back(surface.normals[i]);
    }
    return visible;
}

SurfacePoints sample_sphere(double radius_m, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    SurfacePoints s;
    for (int i = 0; i < kCount; ++i) {
        const Eigen::Vector3d u = random_unit(rng);
        s.positions.push_back(radius_m * u);
        s.normals.push_back(-u);
    }
    return s;
}

// An axis-aligned box centred at the origin, sampled uniformly by area.
SurfacePoints sample_box(const Eigen::Vector3d& size_m, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double areas[3] = {size_m.y() * size_m.z(), size_m.x() * size_m.z(),
                             size_m.x() * size_m.y()};
    const double total = areas[0] + areas[1] + areas[2];
    SurfacePoints s;
    for (int i = 0; i < kCount; ++i) {
        const double pick = unit(rng) * total;
        const int axis = pick < areas[0] ? 0 : (pick < areas[0] + areas[1] ? 1 : 2);
        const double side = unit(rng) < 0.5 ? -1.0 : 1.0;
        Eigen::Vector3d p;
        for (int k = 0; k < 3; ++k) p[k] = (unit(rng) - 0.5) * size_m[k];
        p[axis] = 0.5 * side * size_m[axis];
        Eigen::Vector3d inward = Eigen::Vector3d::Zero();
        inward[axis] = -side;
        s.positions.push_back(p);
        s.normals.push_back(inward);
    }
    return s;
}

// Ellipsoid x²/a² + y²/b² + z²/c² = 1: the image of the unit sphere, kept with probability
// proportional to the area stretch so that points are uniform by area.
SurfacePoints sample_ellipsoid(const Eigen::Vector3d& semi_axes_m, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double a = semi_axes_m.x(), b = semi_axes_m.y(), c = semi_axes_m.z();
    const double stretch_max = std::max({b * c, a * c, a * b});
    SurfacePoints s;
    while (static_cast<int>(s.size()) < kCount) {
        const Eigen::Vector3d u = random_unit(rng);
        const double stretch = Eigen::Vector3d(b * c * u.x(), a * c * u.y(), a * b * u.z()).norm();
        if (unit(rng) * stretch_max > stretch) continue;
        const Eigen::Vector3d p = u.cwiseProduct(semi_axes_m);
        s.positions.push_back(p);
        s.normals.push_back(
            -Eigen::Vector3d(p.x() / (a * a), p.y() / (b * b), p.z() / (c * c)).normalized());
    }
    return s;
}

SurfacePoints sample_mesh_file(const std::string& path, double scale, std::uint64_t seed) {
    MeshSampleParams params;
    params.count = kCount;
    params.seed = seed;
    return sample_mesh_surface(load_mesh(path, scale), params);
}

// The test input: positions with Gaussian noise, normals tilted by up to `tilt_deg` and given a
// random sign. `truth` keeps the true inward normals.
Cloud make_noisy_cloud(const SurfacePoints& truth, double noise_m, double tilt_deg,
                       std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, noise_m);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Cloud cloud;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        const Eigen::Vector3d p =
            truth.positions[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        cloud.positions.push_back(p.cast<float>());
        const Eigen::Vector3d axis = truth.normals[i].unitOrthogonal();
        const double tilt = tilt_deg * M_PI / 180.0 * unit(rng);
        const double spin = 2.0 * M_PI * unit(rng);
        Eigen::Vector3d n = Eigen::AngleAxisd(spin, truth.normals[i]) *
                            (Eigen::AngleAxisd(tilt, axis) * truth.normals[i]);
        if (unit(rng) < 0.5) n = -n;
        cloud.normals.push_back(n.cast<float>());
    }
    return cloud;
}

double fraction_inward(const Cloud& out, const SurfacePoints& truth) {
    std::size_t correct = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
        if (out.normals[i].cast<double>().dot(truth.normals[i]) > 0.0) ++correct;
    }
    return static_cast<double>(correct) / static_cast<double>(truth.size());
}

double counter(const StageReport& report, const std::string& name) {
    for (const auto& [key, value] : report.counters) {
        if (key == name) return value;
    }
    ADD_FAILURE() << "no counter " << name;
    return -1.0;
}

// Orients with the default raycast parameters and returns the worst fraction of inward normals.
double orient_raycast(const SurfacePoints& truth, const std::string& shape,
                      StageReport* report_out = nullptr) {
    // Three draws of noise, tilt and signs per shape; the worst one counts.
    double worst = 1.0;
    for (std::uint64_t seed = 7; seed < 10; ++seed) {
        const Cloud in = make_noisy_cloud(truth, kNoiseM, 3.0, seed);
        StageReport report;
        const Cloud out = OrientNormals(OrientNormalsParams{}).run(in, report);
        EXPECT_TRUE(out.normals_inward);
        EXPECT_EQ(out.positions, in.positions);
        const double fraction = fraction_inward(out, truth);
        std::cout << "[ orient  ] " << shape << ": " << 100.0 * fraction << " % inward, undecided "
                  << counter(report, "undecided") << ", flipped " << counter(report, "flipped")
                  << "\n";
        const std::vector<float>* confidence = out.field(kOrientationConfidenceField);
        EXPECT_NE(confidence, nullptr);
        if (confidence != nullptr) {
            EXPECT_EQ(confidence->size(), out.size());
            for (const float c : *confidence) {
                EXPECT_GE(c, 0.0f);
                EXPECT_LE(c, 1.0f);
            }
        }
        if (report_out != nullptr) *report_out = report;
        worst = std::min(worst, fraction);
    }
    return worst;
}

TEST(OrientNormalsRaycast, SphereRadius5cm) {
    EXPECT_GE(orient_raycast(sample_sphere(0.05, 1), "sphere r = 5 cm"), 0.99);
}

TEST(OrientNormalsRaycast, Box10x6x4cm) {
    EXPECT_GE(orient_raycast(sample_box({0.10, 0.06, 0.04}, 2), "box 10x6x4 cm"), 0.99);
}

TEST(OrientNormalsRaycast, TorusR8cmR3cm) {
    TorusParams params;
    params.major_radius_m = 0.08;
    params.minor_radius_m = 0.03;
    params.count = kCount;
    params.seed = 3;
    EXPECT_GE(orient_raycast(sample_torus(params), "torus R = 8 cm, r = 3 cm"), 0.99);
}

TEST(OrientNormalsRaycast, Ellipsoid12x8x6cm) {
    EXPECT_GE(orient_raycast(sample_ellipsoid({0.06, 0.04, 0.03}, 4), "ellipsoid 12x8x6 cm"), 0.99);
}

TEST(OrientNormalsRaycast, Duck) {
    EXPECT_GE(orient_raycast(sample_mesh_file(data_path("samples/duck.ply"), 0.001, 5), "duck"),
              0.99);
}

TEST(OrientNormalsRaycast, YcbBanana) {
    EXPECT_GE(orient_raycast(sample_mesh_file(data_path("tests/data/ycb_banana.obj"), 1.0, 6),
                             "ycb banana"),
              0.99);
}

// An open cloud: rays through the missing half escape on both sides, so most points have no
// votes and are decided through their neighbours.
TEST(OrientNormalsRaycast, OpenHemisphereIsResolvedFromNeighbours) {
    const SurfacePoints sphere = sample_sphere(0.05, 8);
    SurfacePoints hemisphere;
    for (std::size_t i = 0; i < sphere.size(); ++i) {
        if (sphere.positions[i].z() < 0.0) continue;
        hemisphere.positions.push_back(sphere.positions[i]);
        hemisphere.normals.push_back(sphere.normals[i]);
    }
    StageReport report;
    EXPECT_GE(orient_raycast(hemisphere, "open hemisphere r = 5 cm", &report), 0.99);
    EXPECT_GT(counter(report, "decided_by_propagation"), 0.0);
    EXPECT_EQ(counter(report, "undecided"), 0.0);
    EXPECT_EQ(counter(report, "components_without_evidence"), 0.0);
}

// One view of a sphere: the rays escape everywhere, so the votes say nothing and the known
// sensor position decides, through the evidence and through the sensor rule.
TEST(OrientNormalsRaycast, UndecidedPointsUseTheViewpointWhenOriginsExist) {
    const SurfacePoints sphere = sample_sphere(0.05, 9);
    const Eigen::Vector3d sensor(0.0, 0.0, 0.5);
    const SurfacePoints visible = visible_from(sphere, sensor);
    Cloud in = make_noisy_cloud(visible, kNoiseM, 3.0, 10);
    in.sensors.resize(1);
    in.sensors[0].T_world_sensor.translation() = sensor;
    for (const std::string method : {"raycast", "consistent"}) {
        SCOPED_TRACE(method);
        OrientNormalsParams params;
        params.method = method;
        StageReport report;
        const Cloud out = OrientNormals(params).run(in, report);
        EXPECT_GE(fraction_inward(out, visible), 0.99);
        EXPECT_EQ(counter(report, "undecided"), 0.0);
        EXPECT_EQ(counter(report, "turned_away_from_sensor"), 0.0);
    }
}

// The held-out shapes of the issue: holes cut out, noise, 1% stray points scattered through the
// bounding box. Every surface point must come out inward at 99% or better, with both graph
// methods, and the points the confidence vouches for (>= 0.5) at 99.5% or better.
struct Corrupted {
    Cloud cloud;
    SurfacePoints truth;  ///< the surface points (the first truth.size() of the cloud)
};

Corrupted corrupt(const SurfacePoints& surface, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Eigen::Vector3d lo = surface.positions[0], hi = lo;
    for (const Eigen::Vector3d& p : surface.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const double hole_radius = 0.06 * (hi - lo).norm();
    std::vector<Eigen::Vector3d> centres;
    for (int h = 0; h < 6; ++h) centres.push_back(surface.positions[rng() % surface.size()]);
    SurfacePoints kept;
    for (std::size_t i = 0; i < surface.size(); ++i) {
        bool in_hole = false;
        for (const Eigen::Vector3d& c : centres)
            in_hole |= (surface.positions[i] - c).norm() < hole_radius;
        if (in_hole) continue;
        kept.positions.push_back(surface.positions[i]);
        kept.normals.push_back(surface.normals[i]);
    }
    Corrupted out;
    out.truth = kept;
    out.cloud = make_noisy_cloud(kept, kNoiseM, 3.0, seed + 1);
    const std::size_t strays = kept.size() / 100;
    for (std::size_t i = 0; i < strays; ++i) {
        const Eigen::Vector3d p(lo.x() + unit(rng) * (hi.x() - lo.x()),
                                lo.y() + unit(rng) * (hi.y() - lo.y()),
                                lo.z() + unit(rng) * (hi.z() - lo.z()));
        out.cloud.positions.push_back(p.cast<float>());
        out.cloud.normals.push_back(random_unit(rng).cast<float>());
    }
    return out;
}

void expect_held_out_shape(const SurfacePoints& surface, const std::string& shape,
                           const std::vector<std::string>& methods = {"raycast", "consistent"}) {
    for (const std::string& method : methods) {
        for (std::uint64_t seed = 31; seed < 34; ++seed) {
            SCOPED_TRACE(method + " seed " + std::to_string(seed));
            const Corrupted c = corrupt(surface, seed);
            OrientNormalsParams params;
            params.method = method;
            StageReport report;
            const Cloud out = OrientNormals(params).run(c.cloud, report);
            const std::vector<float>* confidence = out.field(kOrientationConfidenceField);
            ASSERT_NE(confidence, nullptr);
            std::size_t inward = 0, sure = 0, sure_inward = 0;
            for (std::size_t i = 0; i < c.truth.size(); ++i) {
                const bool in = out.normals[i].cast<double>().dot(c.truth.normals[i]) > 0.0;
                inward += in;
                if ((*confidence)[i] >= 0.5f) {
                    ++sure;
                    sure_inward += in;
                }
            }
            const double fraction = static_cast<double>(inward) / c.truth.size();
            std::cout << "[ orient  ] " << shape << ", " << method << ", seed " << seed << ": "
                      << 100.0 * fraction << " % inward, " << sure << " of " << c.truth.size()
                      << " confident, doubtful " << counter(report, "doubtful") << "\n";
            EXPECT_GE(fraction, 0.99);
            EXPECT_GE(sure_inward, 0.995 * static_cast<double>(sure));
            EXPECT_GE(sure, 0.9 * static_cast<double>(c.truth.size()));
        }
    }
}

TEST(OrientNormalsHeldOut, TorusWithHolesNoiseAndStrayPoints) {
    TorusParams params;
    params.major_radius_m = 0.06;
    params.minor_radius_m = 0.025;
    params.count = 3000;
    params.seed = 41;
    expect_held_out_shape(sample_torus(params), "torus R = 6 cm, r = 2.5 cm");
}

TEST(OrientNormalsHeldOut, EllipsoidWithHolesNoiseAndStrayPoints) {
    SurfacePoints s = sample_ellipsoid({0.07, 0.05, 0.025}, 42);
    expect_held_out_shape(s, "ellipsoid 14x10x5 cm");
}

// A thin box: the k-NN graph links its two large faces, whose inward normals point at each
// other, so propagation alone (method consistent, which never breaks an edge) gives whole faces
// the wrong sign (measured: 56% to 89% inward on these three draws); raycast's votes break those
// links.
TEST(OrientNormalsHeldOut, ThinBoxWithHolesNoiseAndStrayPoints) {
    expect_held_out_shape(sample_box({0.10, 0.06, 0.012}, 43), "box 10x6x1.2 cm", {"raycast"});
}

TEST(OrientNormalsRaycast, ObservedNormalsEndUpFacingAwayFromTheirSensor) {
    // A closed sphere, which the ray votes orient inward, with a sensor whose position is known
    // placed at its centre: "a seen surface faces its sensor" (as evidence, then as a rule) wins
    // over every vote, so each observed normal ends up pointing outward, away from the sensor.
    const SurfacePoints sphere = sample_sphere(0.05, 21);
    Cloud in = make_noisy_cloud(sphere, 0.0, 0.0, 22);
    in.sensors.resize(1);  // at the origin, the centre
    // A point marked unobserved (inferred, e.g. by completion) is left to the labelling.
    std::vector<float> observed(in.size(), 1.0f);
    observed[0] = 0.0f;
    in.fields.push_back({"observed", observed});
    for (const std::string method : {"raycast", "consistent"}) {
        SCOPED_TRACE(method);
        OrientNormalsParams params;
        params.method = method;
        StageReport report;
        const Cloud out = OrientNormals(params).run(in, report);
        for (std::size_t i = 1; i < out.size(); ++i)
            EXPECT_GT(out.normals[i].dot(out.positions[i]), 0.0f) << i;
    }

    // A sensor whose position is only assumed (a scan's pose) overrules nothing: the votes stand.
    in.sensors[0].position_known = false;
    StageReport assumed_report;
    const Cloud assumed = OrientNormals(OrientNormalsParams{}).run(in, assumed_report);
    EXPECT_EQ(counter(assumed_report, "turned_away_from_sensor"), 0.0);
    EXPECT_GE(fraction_inward(assumed, sphere), 0.99);
}

TEST(OrientNormalsViewpoint, SphereSeenFromOutsideGetsInwardNormals) {
    const SurfacePoints sphere = sample_sphere(0.05, 11);
    const Eigen::Vector3d sensor(0.3, -0.2, 0.4);
    const SurfacePoints visible = visible_from(sphere, sensor);
    Cloud in = make_noisy_cloud(visible, 0.0, 0.0, 12);
    in.sensors.resize(1);
    in.sensors[0].T_world_sensor.translation() = sensor;
    OrientNormalsParams params;
    params.method = "viewpoint";
    StageReport report;
    const Cloud out = OrientNormals(params).run(in, report);
    EXPECT_TRUE(out.normals_inward);
    EXPECT_EQ(fraction_inward(out, visible), 1.0);
    EXPECT_GT(counter(report, "flipped"), 0.0);
}

TEST(OrientNormalsViewpoint, CloudWithoutOriginsIsRejected) {
    Cloud in = make_noisy_cloud(sample_sphere(0.05, 13), 0.0, 0.0, 14);
    OrientNormalsParams params;
    params.method = "viewpoint";
    StageReport report;
    try {
        (void)OrientNormals(params).run(in, report);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "orient_normals");
        EXPECT_EQ(e.message(),
                  "method viewpoint needs the sensor position of each point; this source has "
                  "none: use method raycast");
    }
}

TEST(OrientNormalsMesh, DuckIsOrientedExactly) {
    const std::string path = data_path("samples/duck.ply");
    const SurfacePoints truth = sample_mesh_file(path, 0.001, 15);
    const Cloud in = make_noisy_cloud(truth, 0.0, 0.0, 16);
    OrientNormalsParams params;
    params.method = "mesh";
    params.mesh = path;
    params.mesh_units = "mm";
    StageReport report;
    const Cloud out = OrientNormals(params).run(in, report);
    EXPECT_TRUE(out.normals_inward);
    EXPECT_EQ(fraction_inward(out, truth), 1.0);
    EXPECT_EQ(counter(report, "nearest_centroid"), 0.0);
}

TEST(OrientNormals, CloudWithoutNormalsIsRejected) {
    Cloud in;
    in.positions = {{0, 0, 0}, {1, 0, 0}};
    StageReport report;
    EXPECT_THROW((void)OrientNormals(OrientNormalsParams{}).run(in, report), InputError);
    const StageContract contract = OrientNormals(OrientNormalsParams{}).contract();
    EXPECT_EQ(contract.needs, kFieldNormals);
    EXPECT_EQ(contract.makes, kFieldInwardNormals);
    EXPECT_FALSE(contract.selects);
}

TEST(OrientNormals, ContractComesFromTheMethod) {
    // viewpoint needs sensors, so a pipeline without them is refused when it is built.
    OrientNormalsParams params;
    params.method = "viewpoint";
    EXPECT_EQ(OrientNormals(params).contract().needs,
              static_cast<std::uint32_t>(kFieldNormals | kFieldSensors));
}

TEST(OrientNormalsMesh, MeshIsLoadedWhenTheStageIsBuilt) {
    OrientNormalsParams params;
    params.method = "mesh";
    params.mesh = "/nonexistent/mesh.ply";
    try {
        OrientNormals stage(params);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "/nonexistent/mesh.ply");
    }
}

void expect_rejected(const OrientNormalsParams& params, const std::string& message) {
    try {
        params.validate();
        ADD_FAILURE() << "expected InputError: " << message;
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "orient_normals");
        EXPECT_EQ(e.message(), message);
    }
    EXPECT_THROW(OrientNormals{params}, InputError);
}

TEST(OrientNormalsParams, ValidateRejectsBadValues) {
    OrientNormalsParams params;
    EXPECT_NO_THROW(params.validate());

    params = {};
    params.method = "normals";
    expect_rejected(params, "method = \"normals\" must be raycast, consistent, viewpoint or mesh");
    params = {};
    params.k = 0;
    expect_rejected(params, "k = 0 must be in [1, 256]");
    params = {};
    params.smoothness = 0;
    expect_rejected(params, "smoothness = 0 must be > 0");
    params = {};
    params.rays = 4;
    expect_rejected(params, "rays = 4 must be odd and >= 1");
    params = {};
    params.rays = -1;
    expect_rejected(params, "rays = -1 must be odd and >= 1");
    params = {};
    params.jitter_deg = 90;
    expect_rejected(params, "jitter_deg = 90 must be in [0, 90)");
    params = {};
    params.disc_radius_scale = 0;
    expect_rejected(params, "disc_radius_scale = 0 must be > 0");
    params = {};
    params.mesh_units = "cm";
    expect_rejected(params, "mesh_units = \"cm\" must be m or mm");
    params = {};
    params.method = "mesh";
    expect_rejected(params, "method mesh needs mesh = <path to a PLY/OBJ/STL file>");
}

}  // namespace
}  // namespace fcgrasp
