// segment_objects on a table scene built in code: a camera looking down along +z at a table at
// z = 1 m, two boxes on it and one distractor for each rejection rule; picks by pixel and point,
// a detector's mask, and the parameter checks. Also Sensor::project and back_project, which the
// stage's pixels rest on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "filters/segment_objects.hpp"
#include "grasp/error.hpp"
#include "tests/common/input_error.hpp"

namespace fcgrasp {
namespace {

using test::expect_input_error;

/// The InputError message of `f`, "" when it throws none.
std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

double counter(const StageReport& report, const std::string& name) {
    for (const auto& [key, value] : report.counters) {
        if (key == name) return value;
    }
    ADD_FAILURE() << "no counter " << name;
    return -1.0;
}

constexpr std::uint32_t kWidth = 640, kHeight = 480;
constexpr double kTableZ = 1.0;  // the table is the plane z = 1 m, seen from above
constexpr double kStep = 0.003;  // object surfaces sampled every 3 mm

/// What each scene point is (the field "truth"): the two boxes to keep, then one distractor per
/// rejection rule.
enum Truth : int {
    kBox1 = 1,       // 10 x 8 x 12 cm: the larger, id 1
    kBox2 = 2,       // 8 x 6 x 8 cm, 10 cm right of box 1: id 2
    kWall = 3,       // 10 x 2 x 40 cm slab: higher than max_height 0.35
    kTray = 4,       // 40 x 20 x 2 cm: wider than max_extent 0.30
    kNoise = 5,      // 20 points: fewer than min_points 40
    kBeyond = 6,     // an 8 cm box 12 cm beyond the table's right edge (x = 0.30)
    kBorder = 7,     // a box at the image's left border, only its part in the image
    kUnderTable = 8  // a patch 10 cm below the table, beside it
};

/// An axis-aligned box standing on the table: lo.z is its top (nearer the camera), hi.z its
/// bottom; lo.z == hi.z is a flat patch.
struct Box {
    Eigen::Vector3d lo, hi;
    Truth truth;
};

Sensor scene_camera() {
    Sensor s;
    s.has_axis = true;
    s.intrinsics = Intrinsics{500.0, 500.0, 319.5, 239.5};
    s.image_width = kWidth;
    s.image_height = kHeight;
    return s;
}

/// The points of the box's top and four sides on a lattice of about kStep (its bottom stands on
/// the table and is not seen).
std::vector<Eigen::Vector3d> box_surface(const Box& b) {
    const Eigen::Vector3d size = b.hi - b.lo;
    const int nx = static_cast<int>(std::lround(size.x() / kStep));
    const int ny = static_cast<int>(std::lround(size.y() / kStep));
    const int nz = static_cast<int>(std::lround(size.z() / kStep));
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i <= nx; ++i)
        for (int j = 0; j <= ny; ++j)
            for (int k = 0; k <= nz; ++k) {
                if (!(i == 0 || i == nx || j == 0 || j == ny || k == 0)) continue;
                p.emplace_back(b.lo.x() + size.x() * i / nx, b.lo.y() + size.y() * j / ny,
                               nz == 0 ? b.lo.z() : b.lo.z() + size.z() * k / nz);
            }
    return p;
}

/// The centroid of the top and four sides of `b` by area (hand-derived: the top at height H,
/// the sides' area 2 (sx + sy) H at mean height H / 2).
Eigen::Vector3d surface_centroid(const Box& b) {
    const Eigen::Vector3d s = b.hi - b.lo;
    const double top = s.x() * s.y(), sides = 2.0 * (s.x() + s.y()) * s.z();
    const double height = (top * s.z() + sides * s.z() / 2.0) / (top + sides);
    return {0.5 * (b.lo.x() + b.hi.x()), 0.5 * (b.lo.y() + b.hi.y()), kTableZ - height};
}

/// The box's pixels: the rectangle [u_min, v_min, u_max, v_max] its corners project to.
std::array<double, 4> projected_rectangle(const Sensor& camera, const Box& b) {
    std::array<double, 4> r = {1e9, 1e9, -1e9, -1e9};
    for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d q((c & 1) ? b.hi.x() : b.lo.x(), (c & 2) ? b.hi.y() : b.lo.y(),
                                (c & 4) ? b.hi.z() : b.lo.z());
        const Eigen::Vector2d px = *camera.project(q);
        r = {std::min(r[0], px.x()), std::min(r[1], px.y()), std::max(r[2], px.x()),
             std::max(r[3], px.y())};
    }
    return r;
}

struct Scene {
    std::vector<Box> boxes;
    Cloud cloud;  // the scene without the table (remove_plane's output), shuffled
    std::vector<int> truth;
    PipelineContext context;           // the support plane and the depth image
    std::vector<int> hit;              // per pixel: the box seen (index), -1 the table, -2 nothing
    std::vector<std::uint8_t> on_top;  // per pixel: seen on the top face of its box
    std::size_t count(Truth t) const {
        return static_cast<std::size_t>(std::count(truth.begin(), truth.end(), t));
    }
    const Box& box(Truth t) const {
        return *std::find_if(boxes.begin(), boxes.end(),
                             [t](const Box& b) { return b.truth == t; });
    }
};

// The table spans x in [-1, 0.30], |y| <= 0.40 at z = 1; its inliers (remove_plane's) are a 5 mm
// grid of its part in the image (x >= -0.635). The depth image is ray cast (rays through pixel
// centres, z = the ray parameter since the direction's z is 1); the cloud samples the boxes.
Scene table_scene() {
    Scene s;
    auto box = [&](Eigen::Vector3d lo, Eigen::Vector3d hi, Truth t) {
        s.boxes.push_back({lo, hi, t});
    };
    // Box 2 first: ids follow size, not input order.
    box({0.00, -0.03, kTableZ - 0.08}, {0.08, 0.03, kTableZ}, kBox2);
    box({-0.20, -0.04, kTableZ - 0.12}, {-0.10, 0.04, kTableZ}, kBox1);
    box({-0.05, -0.25, kTableZ - 0.40}, {0.05, -0.23, kTableZ}, kWall);
    box({-0.20, 0.15, kTableZ - 0.02}, {0.20, 0.35, kTableZ}, kTray);
    box({-0.356, -0.0045, 0.95}, {-0.344, 0.0045, 0.95}, kNoise);  // 5 x 4 points
    box({0.42, -0.04, kTableZ - 0.08}, {0.50, 0.04, kTableZ}, kBeyond);
    box({-0.68, -0.04, kTableZ - 0.05}, {-0.56, 0.04, kTableZ}, kBorder);
    box({0.36, 0.28, 1.10}, {0.40, 0.32, 1.10}, kUnderTable);

    const Sensor camera = scene_camera();
    std::vector<Eigen::Vector3d> points;
    for (const Box& b : s.boxes)
        for (const Eigen::Vector3d& p : box_surface(b)) {
            const Eigen::Vector2d px = *camera.project(p);
            // The border box is cut by the image: only its part inside is seen.
            if (b.truth == kBorder && !(px.x() >= -0.5 && px.x() < kWidth - 0.5)) continue;
            points.push_back(p);
            s.truth.push_back(b.truth);
        }
    std::vector<std::size_t> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::mt19937 rng(7);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<int> truth;
    std::vector<float> truth_field;
    for (const std::size_t i : order) {
        s.cloud.positions.push_back(points[i].cast<float>());
        truth.push_back(s.truth[i]);
        truth_field.push_back(static_cast<float>(s.truth[i]));
    }
    s.truth = truth;
    s.cloud.fields.push_back({"truth", truth_field});
    s.cloud.sensors.push_back(camera);

    DepthImage image;
    image.width = kWidth;
    image.height = kHeight;
    image.z_m.assign(kWidth * kHeight, 0.0f);
    s.hit.assign(kWidth * kHeight, -2);
    s.on_top.assign(kWidth * kHeight, 0);
    for (std::uint32_t v = 0; v < kHeight; ++v)
        for (std::uint32_t u = 0; u < kWidth; ++u) {
            const Eigen::Vector3d d((u - 319.5) / 500.0, (v - 239.5) / 500.0, 1.0);
            double best = std::numeric_limits<double>::infinity();
            int what = -2;
            bool top = false;
            const Eigen::Vector3d t_table = kTableZ * d;
            if (t_table.x() >= -1.0 && t_table.x() <= 0.30 && std::abs(t_table.y()) <= 0.40) {
                best = kTableZ;
                what = -1;
            }
            for (std::size_t k = 0; k < s.boxes.size(); ++k) {
                const Box& b = s.boxes[k];
                double t0 = b.lo.z(), t1 = b.hi.z();  // the z slab (d.z() = 1)
                for (int a = 0; a < 2; ++a) {
                    double ta = b.lo[a] / d[a], tb = b.hi[a] / d[a];
                    if (ta > tb) std::swap(ta, tb);
                    t0 = std::max(t0, ta);
                    t1 = std::min(t1, tb);
                }
                if (t0 <= t1 && t0 > 0.0 && t0 < best) {
                    best = t0;
                    what = static_cast<int>(k);
                    top = t0 == b.lo.z();
                }
            }
            const std::size_t i = static_cast<std::size_t>(v) * kWidth + u;
            s.hit[i] = what;
            s.on_top[i] = top;
            if (what != -2) image.z_m[i] = static_cast<float>(best);
        }
    s.context.depth_images.push_back(image);

    Plane table;
    table.normal = Eigen::Vector3d(0, 0, -1);  // towards the camera
    table.offset = kTableZ;                    // -z + 1 = 0
    for (int i = 0; i <= 187; ++i)
        for (int j = 0; j <= 160; ++j)
            table.inliers.emplace_back(static_cast<float>(-0.635 + 0.005 * i),
                                       static_cast<float>(-0.40 + 0.005 * j),
                                       static_cast<float>(kTableZ));
    s.context.support_plane = table;
    return s;
}

/// The "object" field of `out`, checked against "truth": each point's object id is
/// `id_of(truth)`.
void expect_objects(const Cloud& out, const std::function<int(int)>& id_of) {
    const std::vector<float>* object = out.field(kObjectField);
    const std::vector<float>* truth = out.field("truth");
    ASSERT_NE(object, nullptr);
    ASSERT_NE(truth, nullptr);
    ASSERT_EQ(object->size(), out.size());
    for (std::size_t i = 0; i < out.size(); ++i)
        ASSERT_EQ((*object)[i], static_cast<float>(id_of(static_cast<int>((*truth)[i]))))
            << "point " << i << " of truth " << (*truth)[i];
}

TEST(SegmentObjects, KeepsTheTwoBoxesAndDropsOneClusterPerRule) {
    Scene s = table_scene();
    ASSERT_EQ(s.count(kNoise), 20u);
    StageReport report;
    const Cloud out = SegmentObjects(SegmentObjects::Params{}).run(s.cloud, s.context, report);

    ASSERT_EQ(out.size(), s.count(kBox1) + s.count(kBox2));
    ASSERT_GT(s.count(kBox1), s.count(kBox2));
    expect_objects(out, [](int truth) { return truth == kBox1 ? 1 : truth == kBox2 ? 2 : -1; });
    EXPECT_EQ(counter(report, "objects"), 2.0);
    EXPECT_EQ(counter(report, "dropped_below_support"), static_cast<double>(s.count(kUnderTable)));
    EXPECT_EQ(counter(report, "clusters_too_small"), 1.0);
    EXPECT_EQ(counter(report, "clusters_too_high"), 1.0);
    EXPECT_EQ(counter(report, "clusters_too_large"), 1.0);
    EXPECT_EQ(counter(report, "clusters_cut_by_border"), 1.0);
    EXPECT_EQ(counter(report, "clusters_beyond_support"), 1.0);
    EXPECT_EQ(counter(report, "objects_over_max"), 0.0);
    EXPECT_EQ(counter(report, "link_distance"), 0.01);  // 2.5 x 3 mm spacing < tolerance

    // The objects' table: by id, with the boxes' surface centroids and sizes.
    const Sensor& camera = s.cloud.sensors.front();
    ASSERT_EQ(s.context.objects.size(), 2u);
    for (int k = 0; k < 2; ++k) {
        const ObjectInfo& info = s.context.objects[k];
        const Box& b = s.box(k == 0 ? kBox1 : kBox2);
        SCOPED_TRACE("object " + std::to_string(k + 1));
        EXPECT_EQ(info.id, static_cast<std::uint32_t>(k + 1));
        EXPECT_EQ(info.points, s.count(b.truth));
        EXPECT_LT((info.centroid - surface_centroid(b)).cwiseAbs().maxCoeff(), 0.005)
            << info.centroid.transpose();
        EXPECT_LT((info.extent - (b.hi - b.lo)).cwiseAbs().maxCoeff(), 1e-3)
            << info.extent.transpose();
        ASSERT_TRUE(info.pixel_box.has_value());
        const std::array<double, 4> r = projected_rectangle(camera, b);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR((*info.pixel_box)[c], r[c], 3.0) << c;
    }

    // Their pixels: every pixel seeing a box's top is that box's; no pixel away from the boxes.
    ASSERT_TRUE(s.context.object_labels.has_value());
    const LabelImage& labels = *s.context.object_labels;
    ASSERT_EQ(labels.width, kWidth);
    ASSERT_EQ(labels.height, kHeight);
    ASSERT_EQ(labels.labels.size(), static_cast<std::size_t>(kWidth) * kHeight);
    std::size_t top_pixels[3] = {0, 0, 0};
    for (std::uint32_t v = 0; v < kHeight; ++v)
        for (std::uint32_t u = 0; u < kWidth; ++u) {
            const std::size_t i = static_cast<std::size_t>(v) * kWidth + u;
            const std::uint16_t l = labels.labels[i];
            if (s.hit[i] >= 0 && s.on_top[i]) {
                const Truth t = s.boxes[s.hit[i]].truth;
                if (t == kBox1 || t == kBox2) {
                    ++top_pixels[t];
                    ASSERT_EQ(l, t) << "pixel (" << u << ", " << v << ") sees the top of box " << t;
                }
            }
            if (l == 0) continue;
            ASSERT_TRUE(l == 1 || l == 2) << l;
            const std::array<double, 4> r = projected_rectangle(camera, s.box(Truth(l)));
            ASSERT_TRUE(u >= r[0] - 3 && u <= r[2] + 3 && v >= r[1] - 3 && v <= r[3] + 3)
                << "pixel (" << u << ", " << v << ") labelled " << l;
        }
    // Box 1's top, 10 x 8 cm at 0.88 m, is about 57 x 45 pixels; box 2's, 8 x 6 cm at 0.92 m,
    // about 43 x 33.
    EXPECT_NEAR(static_cast<double>(top_pixels[1]), 57.0 * 45.0, 150.0);
    EXPECT_NEAR(static_cast<double>(top_pixels[2]), 43.0 * 33.0, 100.0);
}

TEST(SegmentObjects, MaxObjectsKeepsTheLargest) {
    Scene s = table_scene();
    SegmentObjects::Params p;
    p.max_objects = 1;
    StageReport report;
    const Cloud out = SegmentObjects(p).run(s.cloud, s.context, report);
    ASSERT_EQ(out.size(), s.count(kBox1));
    expect_objects(out, [](int truth) { return truth == kBox1 ? 1 : -1; });
    EXPECT_EQ(counter(report, "objects"), 1.0);
    EXPECT_EQ(counter(report, "objects_over_max"), 1.0);
    ASSERT_EQ(s.context.objects.size(), 1u);
    EXPECT_EQ(s.context.objects[0].id, 1u);
    ASSERT_TRUE(s.context.object_labels.has_value());
    for (const std::uint16_t l : s.context.object_labels->labels) ASSERT_TRUE(l == 0 || l == 1);
}

TEST(SegmentObjects, PickPointKeepsTheObjectNearestItWithItsId) {
    Scene s = table_scene();
    SegmentObjects::Params p;
    p.pick = ObjectPick::kPoint;
    p.point = {0.04, 0.0, kTableZ - 0.08};  // the middle of box 2's top
    StageReport report;
    const Cloud out = SegmentObjects(p).run(s.cloud, s.context, report);
    ASSERT_EQ(out.size(), s.count(kBox2));
    expect_objects(out, [](int truth) { return truth == kBox2 ? 2 : -1; });
    ASSERT_EQ(s.context.objects.size(), 1u);
    EXPECT_EQ(s.context.objects[0].id, 2u);
    EXPECT_EQ(counter(report, "objects"), 1.0);
}

TEST(SegmentObjects, PickPixelKeepsTheObjectUnderIt) {
    Scene s = table_scene();
    // Box 1's top centre (-0.15, 0, 0.88) projects to (319.5 - 500 * 0.15 / 0.88, 239.5) =
    // (234.27, 239.5): pixel (234, 240) sees its top.
    const std::size_t i = 240 * kWidth + 234;
    ASSERT_TRUE(s.hit[i] >= 0 && s.boxes[s.hit[i]].truth == kBox1 && s.on_top[i]);
    SegmentObjects::Params p;
    p.pick = ObjectPick::kPixel;
    p.pixel = {234, 240};
    StageReport report;
    const Cloud out = SegmentObjects(p).run(s.cloud, s.context, report);
    ASSERT_EQ(out.size(), s.count(kBox1));
    expect_objects(out, [](int truth) { return truth == kBox1 ? 1 : -1; });
    ASSERT_EQ(s.context.objects.size(), 1u);
    EXPECT_EQ(s.context.objects[0].id, 1u);
    ASSERT_TRUE(s.context.object_labels.has_value());
    EXPECT_EQ(s.context.object_labels->labels[i], 1);
}

TEST(SegmentObjects, PickOnNoObjectSaysWhere) {
    const Scene s = table_scene();
    const auto run_pixel = [&](double u, double v, const Cloud& in, PipelineContext context) {
        SegmentObjects::Params p;
        p.pick = ObjectPick::kPixel;
        p.pixel = {u, v};
        StageReport report;
        (void)SegmentObjects(p).run(in, context, report);
    };
    const auto run_point = [&](const std::array<double, 3>& q) {
        SegmentObjects::Params p;
        p.pick = ObjectPick::kPoint;
        p.point = q;
        PipelineContext context = s.context;
        StageReport report;
        (void)SegmentObjects(p).run(s.cloud, context, report);
    };

    // (495, 240) looks between the table's edge (x = 0.30) and the box beyond it: no reading.
    ASSERT_EQ(s.context.depth_images[0].z_m[240 * kWidth + 495], 0.0f);
    expect_input_error([&] { run_pixel(495, 240, s.cloud, s.context); },
                       "segment_objects: pick pixel (495, 240) is a hole of the depth image (no "
                       "reading)");
    // (120, 290) sees the table at (-0.399, 0.101, 1).
    ASSERT_EQ(s.hit[290 * kWidth + 120], -1);
    const std::string table = error_of([&] { run_pixel(120, 290, s.cloud, s.context); });
    EXPECT_EQ(table.rfind("segment_objects: pick pixel (120, 290) at [", 0), 0u) << table;
    EXPECT_NE(table.find(" m is on the support plane (the table), not an object"),
              std::string::npos)
        << table;
    expect_input_error([&] { run_pixel(640, 100, s.cloud, s.context); },
                       "segment_objects: pick pixel (640, 100) is outside the 640 x 480 image");
    expect_input_error([&] { run_pixel(100, 480, s.cloud, s.context); },
                       "segment_objects: pick pixel (100, 480) is outside the 640 x 480 image");
    // Without a camera (no sensor, or a sensor without a depth image) there are no pixels.
    const std::string no_pixels =
        "segment_objects: pick pixel (234, 240): the input has no pixels; a pixel pick needs a "
        "depth image or an organised PCD (use a pick point instead)";
    Cloud no_sensor = s.cloud;
    no_sensor.sensors.clear();
    expect_input_error([&] { run_pixel(234, 240, no_sensor, s.context); }, no_pixels);
    PipelineContext no_image = s.context;
    no_image.depth_images.clear();
    expect_input_error([&] { run_pixel(234, 240, s.cloud, no_image); }, no_pixels);
    // (320, 367) sees the tray's top (0.001, 0.25, 0.98), 2 cm above the table: too large.
    ASSERT_EQ(s.boxes[s.hit[367 * kWidth + 320]].truth, kTray);
    const std::string tray = error_of([&] { run_pixel(320, 367, s.cloud, s.context); });
    EXPECT_EQ(tray.rfind("segment_objects: pick pixel (320, 367) at [", 0), 0u) << tray;
    EXPECT_NE(tray.find(" m is on no object: its nearest point is in a cluster larger than "
                        "max_extent (a wall or furniture, not an object a hand grasps)"),
              std::string::npos)
        << tray;

    expect_input_error(
        [&] {
            run_point({0.0, 0.0, 0.3});
        },
        "segment_objects: pick point [0, 0, 0.3] m is on no object: no point of "
        "the scene (after the earlier stages) is within pick_distance = 0.02 m "
        "of it");
    // On the wall's top, 40 cm above the table.
    expect_input_error(
        [&] {
            run_point({0.0, -0.24, 0.6});
        },
        "segment_objects: pick point [0, -0.24, 0.6] m is on no object: its "
        "nearest point is in a cluster reaching higher above the support plane "
        "than max_height (part of something tall)");
    // On the box beyond the table, and on the noise cluster.
    expect_input_error(
        [&] {
            run_point({0.46, 0.0, 0.92});
        },
        "segment_objects: pick point [0.46, 0, 0.92] m is on no object: its "
        "nearest point is in a cluster standing beyond the support plane's extent "
        "(background; see support_margin)");
    expect_input_error(
        [&] {
            run_point({-0.35, 0.0, 0.95});
        },
        "segment_objects: pick point [-0.35, 0, 0.95] m is on no object: its "
        "nearest point is in a cluster smaller than min_points or min_extent");
}

TEST(SegmentObjects, NoObjectWithinTheLimitsIsAnEmptyResult) {
    Scene s = table_scene();
    SegmentObjects::Params p;
    p.max_extent = 0.05;  // both boxes, the tray and the border box's seen 8 cm are larger
    StageReport report;
    try {
        (void)SegmentObjects(p).run(s.cloud, s.context, report);
        ADD_FAILURE() << "no EmptyResultError";
    } catch (const EmptyResultError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "segment_objects: removed every point (" + std::to_string(s.cloud.size()) +
                      " in): no object stands on the support plane within the limits (1 clusters "
                      "too small, 4 larger than max_extent, 0 cut by the image border); loosen "
                      "them");
    }
}

TEST(SegmentObjects, DetectorMaskLabelsAreTheObjectIds) {
    Scene s = table_scene();
    // Label 7 over box 1's pixels and 9 over box 2's: the rectangles its points project to.
    LabelImage mask;
    mask.width = kWidth;
    mask.height = kHeight;
    mask.labels.assign(static_cast<std::size_t>(kWidth) * kHeight, 0);
    const Sensor& camera = s.cloud.sensors.front();
    for (const auto& [truth, label] : {std::pair<Truth, std::uint16_t>{kBox1, 7}, {kBox2, 9}}) {
        long r[4] = {kWidth, kHeight, -1, -1};
        for (std::size_t i = 0; i < s.cloud.size(); ++i) {
            if (s.truth[i] != truth) continue;
            const Eigen::Vector2d px = *camera.project(s.cloud.positions[i].cast<double>());
            const long u = std::lround(px.x()), v = std::lround(px.y());
            r[0] = std::min(r[0], u), r[1] = std::min(r[1], v);
            r[2] = std::max(r[2], u), r[3] = std::max(r[3], v);
        }
        for (long v = r[1]; v <= r[3]; ++v)
            for (long u = r[0]; u <= r[2]; ++u) mask.labels[v * kWidth + u] = label;
    }
    s.context.object_mask = mask;
    StageReport report;
    const Cloud out = SegmentObjects(SegmentObjects::Params{}).run(s.cloud, s.context, report);
    // No other cluster's point projects into the rectangles.
    ASSERT_EQ(out.size(), s.count(kBox1) + s.count(kBox2));
    expect_objects(out, [](int truth) { return truth == kBox1 ? 7 : truth == kBox2 ? 9 : -1; });
    ASSERT_EQ(s.context.objects.size(), 2u);
    EXPECT_EQ(s.context.objects[0].id, 7u);
    EXPECT_EQ(s.context.objects[0].points, s.count(kBox1));
    EXPECT_EQ(s.context.objects[1].id, 9u);
    EXPECT_EQ(s.context.objects[1].points, s.count(kBox2));
    EXPECT_LT((s.context.objects[1].centroid - surface_centroid(s.box(kBox2))).norm(), 0.005);
    ASSERT_TRUE(s.context.object_labels.has_value());
    EXPECT_EQ(s.context.object_labels->labels[240 * kWidth + 234], 7);
    for (const std::uint16_t l : s.context.object_labels->labels)
        ASSERT_TRUE(l == 0 || l == 7 || l == 9) << l;

    // A mask needs the camera.
    PipelineContext no_image = s.context;
    no_image.depth_images.clear();
    expect_input_error(
        [&] { (void)SegmentObjects(SegmentObjects::Params{}).run(s.cloud, no_image, report); },
        "segment_objects: an object mask needs the camera of a depth image");
}

TEST(SegmentObjects, ValidateNamesTheParameter) {
    const auto bad = [](const std::function<void(SegmentObjects::Params&)>& change,
                        const std::string& what) {
        SegmentObjects::Params p;
        change(p);
        expect_input_error([&] { p.validate(); }, what);
        expect_input_error([&] { (void)SegmentObjects(p); }, what);
    };
    EXPECT_NO_THROW(SegmentObjects::Params{}.validate());
    bad([](auto& p) { p.tolerance = 0; }, "segment_objects: tolerance = 0 must be finite and > 0");
    bad([](auto& p) { p.tolerance = -0.01; },
        "segment_objects: tolerance = -0.01 must be finite and > 0");
    bad([](auto& p) { p.max_height = std::numeric_limits<double>::infinity(); },
        "segment_objects: max_height = inf must be finite and > 0");
    bad([](auto& p) { p.max_extent = 0; },
        "segment_objects: max_extent = 0 must be finite and > 0");
    bad([](auto& p) { p.min_extent = 0.3; },
        "segment_objects: min_extent = 0.3 must be >= 0 and below max_extent");
    bad([](auto& p) { p.min_extent = -0.01; },
        "segment_objects: min_extent = -0.01 must be >= 0 and below max_extent");
    bad([](auto& p) { p.pick_distance = 0; },
        "segment_objects: pick_distance = 0 must be finite and > 0");
    bad([](auto& p) { p.support_margin = -0.01; },
        "segment_objects: support_margin = -0.01 must be finite and >= 0");
    bad([](auto& p) { p.min_points = 0; }, "segment_objects: min_points = 0 must be >= 1");
    bad([](auto& p) { p.border_px = -1; }, "segment_objects: border_px = -1 must be >= 0");
    bad([](auto& p) { p.max_objects = 0; }, "segment_objects: max_objects = 0 must be >= 1");
    bad(
        [](auto& p) {
            p.pick = ObjectPick::kPixel;
            p.pixel = {-1, -1};
        },
        "segment_objects: pixel = (-1, -1) must be a pixel (u, v >= 0) for pick = pixel");
    bad([](auto& p) { p.point = {0, std::nan(""), 0}; }, "segment_objects: point must be finite");
    // The default pixel [-1, -1] is fine without a pixel pick.
    SegmentObjects::Params point;
    point.pick = ObjectPick::kPoint;
    EXPECT_NO_THROW(point.validate());

    EXPECT_EQ(object_pick_from_name("all"), ObjectPick::kAll);
    EXPECT_EQ(object_pick_from_name("pixel"), ObjectPick::kPixel);
    EXPECT_EQ(object_pick_from_name("point"), ObjectPick::kPoint);
    EXPECT_STREQ(object_pick_name(ObjectPick::kPixel), "pixel");
    expect_input_error([] { object_pick_from_name("largest"); },
                       "segment_objects: pick = 'largest' must be all, pixel or point");
}

// Sensor::project and back_project: a camera at (0.1, 0.2, -0.5) turned 90 degrees about y (its
// +z axis along world +x, its +x along world -z).
TEST(Sensor, ProjectAndBackProjectAreInverse) {
    Sensor s = scene_camera();
    s.T_world_sensor.linear() =
        Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    s.T_world_sensor.translation() = Eigen::Vector3d(0.1, 0.2, -0.5);
    // World (1.1, 0.3, -0.6) is (0.1, 0.1, 1.0) in the camera: pixel (500 * 0.1 + 319.5,
    // 500 * 0.1 + 239.5).
    const std::optional<Eigen::Vector2d> px = s.project({1.1, 0.3, -0.6});
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), 369.5, 1e-9);
    EXPECT_NEAR(px->y(), 289.5, 1e-9);
    EXPECT_LT((s.back_project(369.5, 289.5, 1.0) - Eigen::Vector3d(1.1, 0.3, -0.6)).norm(), 1e-12);
    // Depth 2 on the same pixel is twice as far along the ray.
    EXPECT_LT((s.back_project(369.5, 289.5, 2.0) - Eigen::Vector3d(2.1, 0.4, -0.7)).norm(), 1e-12);
    // Behind the camera, on its plane, or without intrinsics: no pixel.
    EXPECT_FALSE(s.project({-0.9, 0.3, -0.6}).has_value());
    EXPECT_FALSE(s.project({0.1, 0.3, -0.6}).has_value());
    Sensor no_intrinsics;
    EXPECT_FALSE(no_intrinsics.project({0, 0, 1}).has_value());
}

}  // namespace
}  // namespace fcgrasp
