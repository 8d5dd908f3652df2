// hand/: the Allegro URDF's kinematics, the placement solver and its refusals. Every placement
// the solver calls feasible is re-verified here by forward kinematics and collision tests written
// plainly from the URDF's text (a tiny string parser below): no code is shared with hand/.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grasp/error.hpp"
#include "hand/hand.hpp"

namespace {

using fcgrasp::HandPlacement;
using fcgrasp::InputError;
using namespace fcgrasp::hand;
using V3 = Eigen::Vector3d;
using Contacts = std::array<V3, 4>;

const std::string kDir = std::string(FCGRASP_SOURCE_DIR) + "/data/hands/allegro_right";
const std::string kUrdf = kDir + "/allegro_hand_right.urdf";

HandSpec allegro_spec() {
    HandSpec s;
    s.urdf = kUrdf;
    s.tips = {"link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"};
    s.package_dirs = {kDir};
    return s;
}

std::shared_ptr<const HandModel> allegro() {
    static const auto m = std::make_shared<const HandModel>(HandModel::load(allegro_spec()));
    return m;
}

// ---------------------------------------------------------------------------------------------
// The independent reference: the URDF read with string searches, FK as plain products.
struct RefShape {
    bool box = true;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    V3 size = V3::Zero();
    double radius = 0;
};
struct RefJoint {
    std::string name, type, parent, child;
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    V3 axis = V3::UnitZ();
    double lower = 0, upper = 0;
};
struct RefHand {
    std::vector<RefJoint> joints;  // file order
    std::map<std::string, std::vector<RefShape>> shapes;
    std::vector<std::string> revolute;  // file order: q's order
};

std::string attr(const std::string& tag, const std::string& name) {
    const auto k = tag.find(" " + name + "=\"");
    if (k == std::string::npos) return "";
    const auto b = k + name.size() + 3;
    return tag.substr(b, tag.find('"', b) - b);
}
std::vector<double> nums(const std::string& s) {
    std::istringstream in(s);
    std::vector<double> v;
    double x;
    while (in >> x) v.push_back(x);
    return v;
}
// The first <tag .../> or <tag ...> opening in text[from, to).
std::string first_tag(const std::string& text, const std::string& tag, std::size_t from,
                      std::size_t to) {
    const auto k = text.find("<" + tag + " ", from);
    if (k == std::string::npos || k >= to) return "";
    return text.substr(k, text.find('>', k) - k + 1);
}
Eigen::Isometry3d origin_of(const std::string& tag) {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    if (tag.empty()) return x;
    auto xyz = nums(attr(tag, "xyz")), rpy = nums(attr(tag, "rpy"));
    xyz.resize(3, 0.0);
    rpy.resize(3, 0.0);
    x.translation() = V3(xyz[0], xyz[1], xyz[2]);
    // URDF: R = Rz(yaw) Ry(pitch) Rx(roll).
    x.linear() = (Eigen::AngleAxisd(rpy[2], V3::UnitZ()) * Eigen::AngleAxisd(rpy[1], V3::UnitY()) *
                  Eigen::AngleAxisd(rpy[0], V3::UnitX()))
                     .toRotationMatrix();
    return x;
}

RefHand parse_ref() {
    std::ifstream in(kUrdf);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string t = ss.str();
    // Strip comments.
    for (auto k = t.find("<!--"); k != std::string::npos; k = t.find("<!--"))
        t.erase(k, t.find("-->", k) + 3 - k);
    RefHand h;
    for (auto k = t.find("<joint "); k != std::string::npos; k = t.find("<joint ", k + 1)) {
        const auto e = t.find("</joint>", k);
        const std::string open = t.substr(k, t.find('>', k) - k + 1);
        RefJoint j;
        j.name = attr(open, "name");
        j.type = attr(open, "type");
        j.parent = attr(first_tag(t, "parent", k, e), "link");
        j.child = attr(first_tag(t, "child", k, e), "link");
        j.origin = origin_of(first_tag(t, "origin", k, e));
        const auto ax = nums(attr(first_tag(t, "axis", k, e), "xyz"));
        if (ax.size() == 3) j.axis = V3(ax[0], ax[1], ax[2]).normalized();
        const std::string lim = first_tag(t, "limit", k, e);
        if (!lim.empty()) {
            j.lower = std::stod(attr(lim, "lower"));
            j.upper = std::stod(attr(lim, "upper"));
        }
        if (j.type == "revolute") h.revolute.push_back(j.name);
        h.joints.push_back(j);
    }
    for (auto k = t.find("<link "); k != std::string::npos; k = t.find("<link ", k + 1)) {
        const auto e = t.find("</link>", k);
        const std::string name = attr(t.substr(k, t.find('>', k) - k + 1), "name");
        for (auto c = t.find("<collision>", k); c != std::string::npos && c < e;
             c = t.find("<collision>", c + 1)) {
            const auto ce = t.find("</collision>", c);
            RefShape s;
            s.origin = origin_of(first_tag(t, "origin", c, ce));
            const std::string box = first_tag(t, "box", c, ce);
            if (!box.empty()) {
                const auto v = nums(attr(box, "size"));
                s.size = V3(v[0], v[1], v[2]);
            } else {
                s.box = false;
                s.radius = std::stod(attr(first_tag(t, "sphere", c, ce), "radius"));
            }
            h.shapes[name].push_back(s);
        }
    }
    return h;
}

const RefHand& ref() {
    static const RefHand h = parse_ref();
    return h;
}

// Link poses by repeated passes over the joints (no assumption on the file's order).
std::map<std::string, Eigen::Isometry3d> ref_fk(const Eigen::Isometry3d& root,
                                                const std::vector<double>& q) {
    const RefHand& h = ref();
    std::map<std::string, Eigen::Isometry3d> pose{{"palm_link", root}};
    std::map<std::string, double> qv;
    for (std::size_t i = 0; i < h.revolute.size(); ++i) qv[h.revolute[i]] = q[i];
    for (bool grew = true; grew;) {
        grew = false;
        for (const auto& j : h.joints) {
            if (pose.count(j.child) || !pose.count(j.parent)) continue;
            Eigen::Isometry3d x = pose[j.parent] * j.origin;
            if (j.type == "revolute") x = x * Eigen::AngleAxisd(qv[j.name], j.axis);
            pose[j.child] = x;
            grew = true;
        }
    }
    return pose;
}

Eigen::Isometry3d pose_of(const HandPlacement& pl) {
    const auto& a = pl.palm_pose;
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    x.linear() = Eigen::Quaterniond(a[6], a[3], a[4], a[5]).normalized().toRotationMatrix();
    x.translation() = V3(a[0], a[1], a[2]);
    return x;
}

struct Scene {
    std::vector<V3> points;
    bool table = false;  // z = 0, free side up
};

// The brute-force verdict: "" or what is wrong.
std::string verify(const Scene& scene, const Contacts& p, const Contacts& n,
                   const HandPlacement& pl, double tol) {
    const RefHand& h = ref();
    const auto& tips = allegro()->tips();
    const double r = 0.012, pen = 1e-3;
    auto config = [&](const std::vector<double>& q, double back, double ttol) -> std::string {
        if (q.size() != h.revolute.size()) return "wrong joint count";
        for (std::size_t i = 0; i < q.size(); ++i) {
            const auto& j = *std::find_if(h.joints.begin(), h.joints.end(), [&](const RefJoint& x) {
                return x.name == h.revolute[i];
            });
            if (q[i] < j.lower - 1e-9 || q[i] > j.upper + 1e-9)
                return "joint " + j.name + " off limits";
        }
        auto pose = ref_fk(pose_of(pl), q);
        for (int i = 0; i < 4; ++i) {
            const V3 tip = pose[tips[pl.fingers[i]]].translation();
            const V3 want = p[i] - (r + back) * n[i];
            if ((tip - want).norm() > ttol) return "tip " + std::to_string(i) + " misses";
        }
        for (const auto& [link, shapes] : h.shapes) {
            for (const auto& s : shapes) {
                const Eigen::Isometry3d x = pose[link] * s.origin;
                if (s.box) {
                    const V3 half = s.size / 2;
                    for (const auto& q3 : scene.points) {
                        const V3 d = x.inverse() * q3;
                        const double depth = (half - d.cwiseAbs()).minCoeff();
                        if (depth > pen) return "point in box of " + link;
                    }
                    if (scene.table)
                        for (int c = 0; c < 8; ++c) {
                            const V3 corner(c & 1 ? half.x() : -half.x(),
                                            c & 2 ? half.y() : -half.y(),
                                            c & 4 ? half.z() : -half.z());
                            if ((x * corner).z() < -pen) return "box of " + link + " under table";
                        }
                } else {
                    const V3 c = x.translation();
                    for (const auto& q3 : scene.points)
                        if ((q3 - c).norm() < s.radius - pen) return "point in sphere of " + link;
                    if (scene.table && c.z() < s.radius - pen) return "sphere under table";
                }
            }
        }
        return "";
    };
    if (!pl.feasible()) return "not feasible";
    std::string why = config(pl.joints, 0, tol + 1e-9);
    if (!why.empty()) return why;
    why = config(pl.pregrasp_joints, 0.02, 2 * tol + 1e-9);
    return why.empty() ? "" : "pre-grasp: " + why;
}

// ---------------------------------------------------------------------------------------------
// Objects.
struct Surface {
    std::vector<V3> p, n;  // points and inward normals
};

Surface sphere_surface(double radius, double spacing) {
    Surface s;
    const int count = static_cast<int>(4 * M_PI * radius * radius / (spacing * spacing));
    const double golden = M_PI * (3 - std::sqrt(5.0));
    for (int i = 0; i < count; ++i) {  // Fibonacci sphere
        const double z = 1 - 2 * (i + 0.5) / count, rr = std::sqrt(1 - z * z);
        const V3 u(rr * std::cos(golden * i), rr * std::sin(golden * i), z);
        s.p.push_back(radius * u);
        s.n.push_back(-u);
    }
    return s;
}

// Upright cylinder on z = 0: side and top (the bottom stands on the table).
Surface cylinder_surface(double radius, double height, double spacing) {
    Surface s;
    const int around = static_cast<int>(2 * M_PI * radius / spacing);
    for (int k = 0; k * spacing <= height; ++k)
        for (int a = 0; a < around; ++a) {
            const double t = 2 * M_PI * a / around;
            s.p.emplace_back(radius * std::cos(t), radius * std::sin(t), k * spacing);
            s.n.emplace_back(-std::cos(t), -std::sin(t), 0);
        }
    for (double x = -radius; x <= radius; x += spacing)
        for (double y = -radius; y <= radius; y += spacing)
            if (x * x + y * y < radius * radius) {
                s.p.emplace_back(x, y, height);
                s.n.emplace_back(0, 0, -1);
            }
    return s;
}

// Do the four normals positively span R³ (0 strictly inside their convex hull)?
bool positively_span(const Contacts& n) {
    Eigen::Matrix<double, 3, 4> A;
    for (int i = 0; i < 4; ++i) A.col(i) = n[i];
    // The null vector of A from AᵀA's smallest eigenvalue; rank 3 needs the next one > 0.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(A.transpose() * A);
    if (es.eigenvalues()[1] < 1e-6) return false;  // coplanar normals span no 3-space
    const Eigen::Vector4d l = es.eigenvectors().col(0);
    return (l.array() > 1e-3).all() || (l.array() < -1e-3).all();
}

// Do the normals' horizontal parts positively span the plane (no gap of 180° between their
// directions)? For an object on a table: the table and friction hold it vertically.
bool positively_span_horizontally(const Contacts& n) {
    std::vector<double> a;
    for (const auto& v : n) {
        if (std::hypot(v.x(), v.y()) < 0.5) return false;
        a.push_back(std::atan2(v.y(), v.x()));
    }
    std::sort(a.begin(), a.end());
    double gap = a.front() + 2 * M_PI - a.back();
    for (std::size_t i = 1; i < a.size(); ++i) gap = std::max(gap, a[i] - a[i - 1]);
    return gap < M_PI - 1e-3;
}

// Deterministic 4-subsets: spread > 2 cm, normals positively spanning (space, or the horizontal
// plane for an object standing on a table).
std::vector<std::pair<Contacts, Contacts>> contact_sets(const Surface& s, int count, unsigned seed,
                                                        bool on_table = false) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::size_t> pick(0, s.p.size() - 1);
    std::vector<std::pair<Contacts, Contacts>> out;
    while (static_cast<int>(out.size()) < count) {
        Contacts p, n;
        for (int i = 0; i < 4; ++i) {
            const auto k = pick(rng);
            p[i] = s.p[k];
            n[i] = s.n[k];
        }
        bool spread = true;
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) spread = spread && (p[a] - p[b]).norm() > 0.02;
        if (spread && (on_table ? positively_span_horizontally(n) : positively_span(n)))
            out.emplace_back(p, n);
    }
    return out;
}

std::shared_ptr<const Obstacles> obstacles_of(const std::vector<V3>& pts, bool table) {
    auto o = std::make_shared<Obstacles>();
    o->add_points(pts);
    if (table) o->set_table(Eigen::Vector4d(0, 0, 1, 0));
    o->finish();
    return o;
}

const char* cause_name(int c) {
    static const char* names[] = {"feasible", "reach", "joint limits", "collision", "pregrasp"};
    return names[c];
}

// ---------------------------------------------------------------------------------------------

TEST(HandModel, LoadsTheAllegro) {
    const auto& m = *allegro();
    EXPECT_EQ(m.name(), "allegro_hand_right");
    EXPECT_EQ(m.dof(), 16);
    EXPECT_EQ(m.joint_names(), ref().revolute);  // q in file order: joint_0.0 … joint_15.0
    EXPECT_EQ(m.joint_names()[2], "joint_2.0");
    EXPECT_DOUBLE_EQ(m.tip_radius(), 0.012);
    EXPECT_DOUBLE_EQ(m.lower()[12], 0.263);
    EXPECT_DOUBLE_EQ(m.upper()[15], 1.719);
    EXPECT_EQ(m.links()[0].name, "palm_link");
    for (const auto& l : m.links()) {
        EXPECT_FALSE(l.mesh.empty()) << l.name;
        EXPECT_TRUE(std::ifstream(l.mesh).good()) << l.mesh;
    }
    // Spread fingertips: over 15 cm apart at most (index to thumb), under 40 cm.
    EXPECT_GT(m.max_tip_distance(), 0.15);
    EXPECT_LT(m.max_tip_distance(), 0.40);
    const auto info = m.info();
    EXPECT_EQ(info.tips[3], "link_15.0_tip");
}

TEST(HandModel, ShippedHand) {
    const auto s = shipped_hand("allegro_right");
    ASSERT_TRUE(s.has_value());
    EXPECT_TRUE(std::ifstream(s->urdf).good()) << s->urdf;
    EXPECT_EQ(s->tips[1], "link_7.0_tip");
    EXPECT_FALSE(shipped_hand("shadow").has_value());
    const auto m = HandModel::load(*s);
    EXPECT_EQ(m.name(), "allegro_right");
    EXPECT_EQ(shipped_hand_names(), std::vector<std::string>{"allegro_right"});
}

TEST(HandModel, AURDFWithoutTipsTakesItsFourLeafLinks) {
    HandSpec spec;
    spec.urdf = shipped_hand("allegro_right")->urdf;  // `--hand PATH.urdf`: no tips given
    const HandModel m = HandModel::load(spec);
    EXPECT_EQ(m.tips(), (std::array<std::string, 4>{"link_3.0_tip", "link_7.0_tip", "link_11.0_tip",
                                                    "link_15.0_tip"}));
    EXPECT_DOUBLE_EQ(m.tip_radius(), 0.012);
    // Meshes resolve against the URDF's folder by default.
    EXPECT_TRUE(std::ifstream(m.links()[m.tip_links()[0]].mesh).good())
        << m.links()[m.tip_links()[0]].mesh;
}

TEST(HandModel, ForwardKinematicsByHand) {
    const auto& m = *allegro();
    Eigen::VectorXd q = Eigen::VectorXd::Zero(16);
    // q = 0, index finger: joint_0.0 at (0, 0.0435, -0.001542) with roll a = -0.08726646 (-5°);
    // then 0.0164 + 0.054 + 0.0384 + 0.0267 = 0.1355 along that frame's z, which in the palm is
    // Rx(a)·z = (0, -sin a, cos a) = (0, 0.0871557, 0.9961947):
    //   tip = (0, 0.0435 + 0.1355·0.0871557, -0.001542 + 0.1355·0.9961947)
    //       = (0, 0.0553096, 0.1334424).
    V3 tip = m.tip_centre(0, Eigen::Isometry3d::Identity(), q);
    EXPECT_NEAR(tip.x(), 0.0, 1e-7);
    EXPECT_NEAR(tip.y(), 0.0553096, 1e-6);
    EXPECT_NEAR(tip.z(), 0.1334424, 1e-6);
    // joint_1.0 (axis y) at +90°: past it the remaining 0.054 + 0.0384 + 0.0267 = 0.1191 runs
    // along Ry(90°)·z = +x of link_0.0 (= the palm's x, the roll is about x). joint_1.0 sits at
    // 0.0164 up link_0.0's z:
    //   tip = (0.1191, 0.0435 + 0.0164·0.0871557, -0.001542 + 0.0164·0.9961947)
    //       = (0.1191, 0.0449294, 0.0147956).
    q[1] = M_PI / 2;
    tip = m.tip_centre(0, Eigen::Isometry3d::Identity(), q);
    EXPECT_NEAR(tip.x(), 0.1191, 1e-6);
    EXPECT_NEAR(tip.y(), 0.0449294, 1e-6);
    EXPECT_NEAR(tip.z(), 0.0147956, 1e-6);
    // The middle finger at q = 0 has no roll: (0, 0, 0.0007 + 0.1355) = (0, 0, 0.1362).
    tip = m.tip_centre(1, Eigen::Isometry3d::Identity(), Eigen::VectorXd::Zero(16));
    EXPECT_NEAR((tip - V3(0, 0, 0.1362)).norm(), 0, 1e-9);
    // A root pose moves everything rigidly; link_poses agrees with tip_centre and with the
    // test's own FK for random joints.
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 20; ++k) {
        std::vector<double> qv(16);
        for (int i = 0; i < 16; ++i) {
            qv[i] = m.lower()[i] + u(rng) * (m.upper()[i] - m.lower()[i]);
            q[i] = qv[i];
        }
        Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
        root.linear() =
            Eigen::AngleAxisd(u(rng) * 6, V3(u(rng), u(rng), 1).normalized()).toRotationMatrix();
        root.translation() = V3(u(rng), u(rng), u(rng));
        const auto poses = m.link_poses(root, q);
        auto mine = ref_fk(root, qv);
        for (std::size_t l = 0; l < m.links().size(); ++l)
            EXPECT_LT((poses[l].matrix() - mine[m.links()[l].name].matrix()).norm(), 1e-12);
        for (int t = 0; t < 4; ++t)
            EXPECT_LT((m.tip_centre(t, root, q) - mine[m.tips()[t]].translation()).norm(), 1e-12);
    }
}

TEST(HandModel, BadInputs) {
    auto expect_error = [](HandSpec s, const std::string& what) {
        try {
            HandModel::load(s);
            ADD_FAILURE() << "no error for " << what;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), s.urdf) << what;
            EXPECT_FALSE(e.message().empty());
        }
    };
    HandSpec s = allegro_spec();
    s.urdf = kDir + "/no_such.urdf";
    expect_error(s, "missing file");
    s = allegro_spec();
    s.urdf = kDir + "/SOURCE.md";
    expect_error(s, "not a URDF");
    s = allegro_spec();
    s.tips[0] = "link_3.0_tipx";
    expect_error(s, "unknown tip");
    try {
        HandModel::load(s);
    } catch (const InputError& e) {
        EXPECT_NE(e.message().find("link_3.0_tipx"), std::string::npos);
        EXPECT_NE(e.message().find("palm_link"), std::string::npos);  // lists the links
    }
    s = allegro_spec();
    s.tips = {"link_3.0_tip", "link_3.0_tip", "link_3.0_tip", "link_15.0_tip"};
    expect_error(s, "three equal tips");
    s = allegro_spec();
    s.tips[0] = "link_3.0";  // a box, no sphere, and no tip_radius
    expect_error(s, "tip without a sphere");
    s.tip_radius = 0.01;
    EXPECT_NO_THROW(HandModel::load(s));
}

// Random joints within limits and a random palm pose → tips → contacts → solve → the same tips.
TEST(HandSolver, RoundTrips) {
    const auto model = allegro();
    SolverParams params;
    params.tip_tolerance = 1e-4;
    const HandSolver solver(model, std::make_shared<Obstacles>(), params);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0, 1);
    const int trips = 50;
    int reached = 0;
    for (int k = 0; k < trips; ++k) {
        Eigen::VectorXd q(16);
        for (int i = 0; i < 16; ++i)
            q[i] = model->lower()[i] + u(rng) * (model->upper()[i] - model->lower()[i]);
        Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
        root.linear() = Eigen::Quaterniond(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5)
                            .normalized()
                            .toRotationMatrix();
        root.translation() = V3(u(rng), u(rng), u(rng)) * 0.2;
        Contacts tips, p, n;
        V3 c = V3::Zero();
        for (int t = 0; t < 4; ++t) {
            tips[t] = model->tip_centre(t, root, q);
            c += tips[t] / 4;
        }
        for (int t = 0; t < 4; ++t) {
            n[t] = (c - tips[t]).normalized();
            p[t] = tips[t] + 0.012 * n[t];
        }
        const HandPlacement pl = solver.solve(p, n);
        // Empty obstacles: only reach (or limits) can refuse the contacts; kPregrasp means the
        // tips were reached but the pre-grasp 2 cm back was not.
        if (pl.cause != HandPlacement::kFeasible && pl.cause != HandPlacement::kPregrasp) continue;
        const Eigen::VectorXd qs = Eigen::Map<const Eigen::VectorXd>(pl.joints.data(), 16);
        double worst = 0;
        for (int i = 0; i < 4; ++i)
            worst = std::max(worst,
                             (model->tip_centre(pl.fingers[i], pose_of(pl), qs) - tips[i]).norm());
        EXPECT_LT(worst, 1e-4);
        EXPECT_LT(pl.tip_error, 1e-4);
        for (int i = 0; i < 16; ++i) {
            EXPECT_GE(qs[i], model->lower()[i]);
            EXPECT_LE(qs[i], model->upper()[i]);
        }
        if (worst < 1e-4) ++reached;
        if (pl.feasible()) {
            EXPECT_EQ(recheck(*model, Obstacles(), p, n, pl, params), "");
            EXPECT_EQ(verify(Scene{}, p, n, pl, 1e-4), "");
        }
    }
    std::printf("round trips: %d of %d reached within 0.1 mm\n", reached, trips);
    EXPECT_GE(reached, 45);  // ≥ 90%
}

struct ObjectRun {
    int feasible = 0, tried = 0;
    std::array<int, 5> causes{};
    std::vector<double> ms, feasible_ms;
};

ObjectRun run_object(const Surface& s, const Scene& scene, int sets, unsigned seed) {
    const auto model = allegro();
    const auto obs = obstacles_of(scene.points, scene.table);
    const HandSolver solver(model, obs);
    ObjectRun run;
    for (const auto& [p, n] : contact_sets(s, sets, seed, scene.table)) {
        const auto t0 = std::chrono::steady_clock::now();
        const HandPlacement pl = solver.solve(p, n);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        run.ms.push_back(ms);
        ++run.tried;
        ++run.causes[pl.cause];
        if (!pl.feasible()) continue;
        run.feasible_ms.push_back(ms);
        ++run.feasible;
        EXPECT_EQ(recheck(*model, *obs, p, n, pl), "");
        EXPECT_EQ(verify(scene, p, n, pl, 1e-3), "");
        EXPECT_GE(pl.clearance, -1e-3);
        // Deterministic: the same contacts give the same placement.
        const HandPlacement again = solver.solve(p, n);
        EXPECT_EQ(again.joints, pl.joints);
        EXPECT_EQ(again.palm_pose, pl.palm_pose);
    }
    return run;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

void report(const char* what, const ObjectRun& r) {
    std::printf(
        "%s: %d of %d feasible (reach %d, limits %d, collision %d, pregrasp %d); median "
        "%.3f ms per solve, %.3f ms per feasible solve\n",
        what, r.feasible, r.tried, r.causes[1], r.causes[2], r.causes[3], r.causes[4], median(r.ms),
        median(r.feasible_ms));
}

TEST(HandSolver, SphereGrasps) {
    const Surface s = sphere_surface(0.03, 0.002);
    const ObjectRun r = run_object(s, Scene{s.p, false}, 200, 5);
    report("sphere 6 cm", r);
    EXPECT_GE(r.feasible, 10);
}

TEST(HandSolver, CylinderOnTableGrasps) {
    const Surface s = cylinder_surface(0.03, 0.12, 0.002);
    const ObjectRun r = run_object(s, Scene{s.p, true}, 200, 7);
    report("cylinder 6 x 12 cm on a table", r);
    EXPECT_GE(r.feasible, 10);
}

// A reachable grasp: the mid posture's tips with the palm at the origin, normals toward the
// tips' centroid.
std::pair<Contacts, Contacts> reachable_contacts() {
    const auto& m = *allegro();
    Eigen::VectorXd q(16);
    for (int i = 0; i < 16; ++i) q[i] = m.lower()[i] + 0.5 * (m.upper()[i] - m.lower()[i]);
    for (int i : {0, 4, 8}) q[i] = 0;
    Contacts tips, p, n;
    V3 c = V3::Zero();
    for (int t = 0; t < 4; ++t) {
        tips[t] = m.tip_centre(t, Eigen::Isometry3d::Identity(), q);
        c += tips[t] / 4;
    }
    for (int t = 0; t < 4; ++t) {
        n[t] = (c - tips[t]).normalized();
        p[t] = tips[t] + 0.012 * n[t];
    }
    return {p, n};
}

TEST(HandSolver, Refusals) {
    const auto model = allegro();
    const auto [p0, n0] = reachable_contacts();
    {  // The reference grasp itself is feasible in free space.
        const HandSolver solver(model, std::make_shared<Obstacles>());
        const auto pl = solver.solve(p0, n0);
        EXPECT_TRUE(pl.feasible()) << cause_name(pl.cause);
    }
    {  // 40 cm apart: out of reach.
        Contacts p = p0;
        p[3] += V3(0.4, 0, 0);
        const HandSolver solver(model, std::make_shared<Obstacles>());
        EXPECT_EQ(solver.solve(p, n0).cause, HandPlacement::kReach);
    }
    {  // A contact 5 mm under the table (z = 0): the tip sphere would penetrate it.
        double low = 1e9;
        for (const auto& p : p0) low = std::min(low, p.z());
        auto obs = std::make_shared<Obstacles>();
        obs->set_table(Eigen::Vector4d(0, 0, 1, -(low + 0.005)));
        obs->finish();
        const HandSolver solver(model, obs);
        EXPECT_EQ(solver.solve(p0, n0).cause, HandPlacement::kCollision);
    }
    {  // Contact 0 on the inner face of a slot 15 mm wide: the 12 mm tip cannot fit.
        const V3 nn = n0[0];
        const V3 a = nn.unitOrthogonal(), b = nn.cross(a);
        std::vector<V3> walls;
        for (double x = -0.015; x <= 0.015; x += 0.0015)
            for (double y = -0.015; y <= 0.015; y += 0.0015) {
                walls.push_back(p0[0] + x * a + y * b);               // the contact's wall
                walls.push_back(p0[0] - 0.015 * nn + x * a + y * b);  // the facing wall
            }
        const HandSolver solver(model, obstacles_of(walls, false));
        EXPECT_EQ(solver.solve(p0, n0).cause, HandPlacement::kCollision);
        // Without the facing wall it fits.
        std::vector<V3> one;
        for (std::size_t i = 0; i < walls.size(); i += 2) one.push_back(walls[i]);
        const HandSolver open(model, obstacles_of(one, false));
        const auto pl = open.solve(p0, n0);
        EXPECT_TRUE(pl.feasible()) << cause_name(pl.cause);
        EXPECT_EQ(verify(Scene{one, false}, p0, n0, pl, 1e-3), "");
    }
}

TEST(HandSolver, RecheckFindsFaults) {
    const auto model = allegro();
    const auto [p, n] = reachable_contacts();
    const Obstacles none;
    const HandSolver solver(model, std::make_shared<Obstacles>());
    HandPlacement pl = solver.solve(p, n);
    ASSERT_TRUE(pl.feasible());
    EXPECT_EQ(recheck(*model, none, p, n, pl), "");
    HandPlacement moved = pl;
    moved.palm_pose[0] += 0.0032;
    EXPECT_NE(recheck(*model, none, p, n, moved).find("mm from its contact"), std::string::npos)
        << recheck(*model, none, p, n, moved);
    HandPlacement off = pl;
    off.joints[13] = model->upper()[13] + 0.1;
    EXPECT_NE(recheck(*model, none, p, n, off).find("joint_13.0"), std::string::npos);
}

TEST(Obstacles, Triangles) {
    // A triangle through a box's centre: penetration; one 1 cm away: clearance 1 cm.
    Obstacles o;
    o.add_triangles({V3(-1, -1, 0), V3(1, -1, 0), V3(0, 1, 0), V3(-1, -1, 0.025), V3(1, -1, 0.025),
                     V3(0, 1, 0.025)},
                    {{0, 1, 2}, {3, 4, 5}});
    o.finish();
    Eigen::Isometry3d box = Eigen::Isometry3d::Identity();
    box.translation() = V3(0, 0, -0.015);
    EXPECT_NEAR(o.box_clearance(box, V3(0.01, 0.01, 0.01), 0.05), 0.010, 1e-12);
    box.translation() = V3(0, 0, 0.001);
    EXPECT_NEAR(o.box_clearance(box, V3(0.01, 0.01, 0.01), 0.05), -0.004, 1e-12);
    EXPECT_NEAR(o.sphere_clearance(V3(0, 0, 0.012), 0.01, 0.05), 0.002, 1e-12);
    EXPECT_NEAR(o.sphere_clearance(V3(0, 0, 0.005), 0.01, 0.05), -0.005, 1e-12);
    EXPECT_NEAR(o.sphere_clearance(V3(5, 0, 0.0125), 0.01, 0.05), 0.05, 1e-12);  // far: the limit

    // A 6 cm cube as 12 triangles: grasps on its faces, checked against its dense points.
    std::vector<V3> v;
    for (int c = 0; c < 8; ++c)
        v.emplace_back(c & 1 ? 0.03 : -0.03, c & 2 ? 0.03 : -0.03, c & 4 ? 0.03 : -0.03);
    std::vector<std::array<std::uint32_t, 3>> f = {{0, 1, 3}, {0, 3, 2}, {4, 5, 7}, {4, 7, 6},
                                                   {0, 1, 5}, {0, 5, 4}, {2, 3, 7}, {2, 7, 6},
                                                   {0, 2, 6}, {0, 6, 4}, {1, 3, 7}, {1, 7, 5}};
    auto cube = std::make_shared<Obstacles>();
    cube->add_triangles(v, f);
    cube->finish();
    std::vector<V3> dense;
    for (int axis = 0; axis < 3; ++axis)
        for (int side : {-1, 1})
            for (double x = -0.029; x <= 0.029; x += 0.002)
                for (double y = -0.029; y <= 0.029; y += 0.002) {
                    V3 pt;
                    pt[axis] = 0.03 * side;
                    pt[(axis + 1) % 3] = x;
                    pt[(axis + 2) % 3] = y;
                    dense.push_back(pt);
                }
    // Cube grasps: k contacts on one face, 4 − k on the opposite one (k = 1..3), spread > 2 cm.
    std::vector<std::pair<Contacts, Contacts>> sets;
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> uf(-0.02, 0.02);
    while (sets.size() < 60) {
        const int axis = static_cast<int>(rng() % 3), k = 1 + static_cast<int>(rng() % 3);
        Contacts p, n;
        for (int i = 0; i < 4; ++i) {
            const double side = i < k ? 1.0 : -1.0;
            p[i][axis] = 0.03 * side;
            p[i][(axis + 1) % 3] = uf(rng);
            p[i][(axis + 2) % 3] = uf(rng);
            n[i] = -side * V3::Unit(axis);
        }
        bool spread = true;
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) spread = spread && (p[a] - p[b]).norm() > 0.02;
        if (spread) sets.emplace_back(p, n);
    }
    const HandSolver solver(allegro(), cube);
    int feasible = 0;
    for (const auto& [p, n] : sets) {
        const auto pl = solver.solve(p, n);
        if (!pl.feasible()) continue;
        ++feasible;
        EXPECT_EQ(recheck(*allegro(), *cube, p, n, pl), "");
        EXPECT_EQ(verify(Scene{dense, false}, p, n, pl, 1e-3), "");
    }
    std::printf("cube of triangles: %d of 60 feasible\n", feasible);
    EXPECT_GE(feasible, 1);
}

TEST(HandSolver, CheckPredicateAndThreads) {
    const Surface s = sphere_surface(0.03, 0.002);
    const HandSolver solver(allegro(), obstacles_of(s.p, false));
    const fcgrasp::HandCheck check = solver.check();
    const auto sets = contact_sets(s, 8, 21);
    std::vector<HandPlacement> serial;
    for (const auto& [p, n] : sets) {
        const auto a = check(p, n), b = solver.solve(p, n);
        EXPECT_EQ(a.cause, b.cause);
        EXPECT_EQ(a.joints, b.joints);
        serial.push_back(a);
    }
    // Two threads sharing the predicate: the same placements (thread-safe, deterministic).
    std::vector<HandPlacement> par(sets.size());
    auto work = [&](std::size_t first) {
        for (std::size_t i = first; i < sets.size(); i += 2)
            par[i] = check(sets[i].first, sets[i].second);
    };
    std::thread t0(work, 0), t1(work, 1);
    t0.join();
    t1.join();
    for (std::size_t i = 0; i < sets.size(); ++i) {
        EXPECT_EQ(par[i].cause, serial[i].cause);
        EXPECT_EQ(par[i].joints, serial[i].joints);
        EXPECT_EQ(par[i].palm_pose, serial[i].palm_pose);
    }
}

}  // namespace

namespace {

// The grid's box and sphere clearances against brute force over every point.
TEST(Obstacles, PointsAgreeWithBruteForce) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    std::vector<V3> pts;
    for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
    Obstacles o;
    o.add_points(pts);
    o.finish();
    for (int k = 0; k < 300; ++k) {
        Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
        x.linear() =
            Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
        x.translation() = V3(u(rng), u(rng), u(rng)) * 1.2;
        const V3 size = V3(u(rng) + 0.06, u(rng) + 0.06, u(rng) + 0.06) * 0.5;
        const double limit = 0.01;
        double brute = limit, sb = limit;
        for (const auto& p : pts) {
            const V3 q = (x.inverse() * p).cwiseAbs() - size / 2;
            brute = std::min(brute, q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0));
            sb = std::min(sb, (p - x.translation()).norm() - 0.012);
        }
        EXPECT_NEAR(o.box_clearance(x, size, limit), brute, 1e-12);
        EXPECT_NEAR(o.sphere_clearance(x.translation(), 0.012, limit), sb, 1e-12);
    }
}

}  // namespace
