// HandModel: the URDF (parsed by urdfdom) flattened into arrays of links and joints, parents
// before children, so that forward kinematics is one pass of Eigen isometry products (no KDL: the
// tree is tiny and this is the solver's inner loop).
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>

#include "grasp/error.hpp"
#include "hand/hand.hpp"

namespace fcgrasp::hand {
namespace {

namespace fs = std::filesystem;

Eigen::Isometry3d to_iso(const urdf::Pose& p) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
    // urdf::Rotation is a quaternion (x, y, z, w) already computed from rpy by the parser.
    Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
    t.linear() = q.normalized().toRotationMatrix();
    return t;
}

// The joints' names in the order they appear in the file: urdfdom keeps joints in a std::map
// (sorted by name: "joint_10.0" before "joint_2.0"), but q's order is the URDF's, as documented.
std::vector<std::string> element_order_in_file(const std::string& text, const std::string& tag) {
    std::vector<std::string> names;
    // Drop comments first: a commented-out joint is not a joint.
    static const std::regex comment("<!--[\\s\\S]*?-->");
    const std::string clean = std::regex_replace(text, comment, "");
    const std::regex joint_re("<" + tag + "\\b[^>]*?\\bname\\s*=\\s*\"([^\"]*)\"");
    for (auto it = std::sregex_iterator(clean.begin(), clean.end(), joint_re);
         it != std::sregex_iterator(); ++it)
        names.push_back((*it)[1].str());
    return names;
}

std::vector<std::string> joint_order_in_file(const std::string& text) {
    return element_order_in_file(text, "joint");
}

// `package://NAME/rest`: DIR/NAME/rest, then DIR/rest (the package's first component stripped),
// for each DIR in order; plain paths relative to the URDF's folder.
std::string resolve_mesh(const std::string& filename, const std::vector<std::string>& dirs,
                         const fs::path& urdf_dir) {
    std::string rest = filename;
    const std::string pkg = "package://", file = "file://";
    std::error_code ec;
    if (rest.compare(0, pkg.size(), pkg) == 0) {
        rest = rest.substr(pkg.size());
        const auto slash = rest.find('/');
        const std::string stripped = slash == std::string::npos ? rest : rest.substr(slash + 1);
        std::vector<std::string> search = dirs;
        if (search.empty()) search.push_back(urdf_dir.string());
        for (const auto& dir : search) {
            for (const auto& cand : {fs::path(dir) / rest, fs::path(dir) / stripped})
                if (fs::is_regular_file(cand, ec)) return cand.lexically_normal().string();
        }
        return "";
    }
    if (rest.compare(0, file.size(), file) == 0) rest = rest.substr(file.size());
    fs::path p(rest);
    if (p.is_relative()) p = urdf_dir / p;
    return fs::is_regular_file(p, ec) ? p.lexically_normal().string() : "";
}

}  // namespace

HandModel HandModel::load(const HandSpec& spec) {
    const std::string& path = spec.urdf;
    std::ifstream in(path, std::ios::binary);
    if (!in || fs::is_directory(path))
        throw InputError(path,
                         "cannot read the URDF file (missing or unreadable); give the path "
                         "of a readable .urdf file");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(text);
    if (!urdf || !urdf->getRoot())
        throw InputError(path,
                         "is not a valid URDF (urdfdom could not parse it); expected a "
                         "<robot> with links and joints");

    HandModel m;
    m.urdf_ = path;
    m.name_ = spec.name.empty() ? urdf->getName() : spec.name;
    const fs::path urdf_dir = fs::path(path).parent_path();

    // Flatten the tree depth-first from the root: parents before children.
    std::map<std::string, int> link_index;
    std::vector<urdf::JointConstSharedPtr> ujoints;
    std::function<void(const urdf::LinkConstSharedPtr&, int)> visit =
        [&](const urdf::LinkConstSharedPtr& ul, int parent_joint) {
            Link link;
            link.name = ul->name;
            link.parent_joint = parent_joint;
            for (const auto& c : ul->collision_array) {
                if (!c || !c->geometry) continue;
                CollisionShape s;
                s.origin = to_iso(c->origin);
                if (c->geometry->type == urdf::Geometry::BOX) {
                    const auto& b = static_cast<const urdf::Box&>(*c->geometry);
                    s.kind = CollisionShape::kBox;
                    s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
                } else if (c->geometry->type == urdf::Geometry::SPHERE) {
                    s.kind = CollisionShape::kSphere;
                    s.radius = static_cast<const urdf::Sphere&>(*c->geometry).radius;
                } else if (c->geometry->type == urdf::Geometry::CYLINDER) {
                    // A cylinder (axis z) as its bounding box: conservative for collision.
                    const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
                    s.kind = CollisionShape::kBox;
                    s.size = Eigen::Vector3d(2 * cy.radius, 2 * cy.radius, cy.length);
                } else {
                    continue;  // collision meshes are not used (the Allegro URDF has none)
                }
                link.collision.push_back(s);
            }
            if (ul->visual && ul->visual->geometry &&
                ul->visual->geometry->type == urdf::Geometry::MESH) {
                const auto& mesh = static_cast<const urdf::Mesh&>(*ul->visual->geometry);
                link.mesh = resolve_mesh(mesh.filename, spec.package_dirs, urdf_dir);
                link.visual_origin = to_iso(ul->visual->origin);
                link.mesh_scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
            }
            const int me = static_cast<int>(m.links_.size());
            link_index[link.name] = me;
            m.links_.push_back(std::move(link));
            for (const auto& uj : ul->child_joints) {
                Joint j;
                j.name = uj->name;
                j.parent_link = me;
                j.origin = to_iso(uj->parent_to_joint_origin_transform);
                switch (uj->type) {
                    case urdf::Joint::FIXED:
                        j.kind = Joint::kFixed;
                        break;
                    case urdf::Joint::REVOLUTE:
                    case urdf::Joint::CONTINUOUS: {
                        j.kind = Joint::kRevolute;
                        Eigen::Vector3d a(uj->axis.x, uj->axis.y, uj->axis.z);
                        if (a.norm() < 1e-12)
                            throw InputError(path, "joint '" + uj->name + "' has a zero axis");
                        j.axis = a.normalized();
                        if (uj->type == urdf::Joint::CONTINUOUS) {
                            j.lower = -M_PI;
                            j.upper = M_PI;
                        } else {
                            if (!uj->limits || !(uj->limits->lower < uj->limits->upper))
                                throw InputError(path, "revolute joint '" + uj->name +
                                                           "' has no <limit lower upper> (or "
                                                           "lower >= upper); give its limits");
                            j.lower = uj->limits->lower;
                            j.upper = uj->limits->upper;
                        }
                        break;
                    }
                    default:
                        throw InputError(path, "joint '" + uj->name +
                                                   "' is neither fixed, revolute nor continuous; "
                                                   "only those are supported");
                }
                const int ji = static_cast<int>(m.joints_.size());
                m.joints_.push_back(j);
                ujoints.push_back(uj);
                const auto child = urdf->getLink(uj->child_link_name);
                if (!child) throw InputError(path, "joint '" + uj->name + "' has no child link");
                visit(child, ji);
            }
        };
    visit(urdf->getRoot(), -1);
    for (auto& j : m.joints_)
        j.child_link = link_index.at(ujoints[&j - m.joints_.data()]->child_link_name);

    // q's order: the revolute joints in file order (any the scan missed: in tree order).
    std::vector<std::string> order;
    for (const auto& name : joint_order_in_file(text))
        for (const auto& j : m.joints_)
            if (j.name == name && j.kind == Joint::kRevolute &&
                std::find(order.begin(), order.end(), name) == order.end())
                order.push_back(name);
    for (const auto& j : m.joints_)
        if (j.kind == Joint::kRevolute &&
            std::find(order.begin(), order.end(), j.name) == order.end())
            order.push_back(j.name);
    m.joint_names_ = order;
    m.lower_.resize(m.dof());
    m.upper_.resize(m.dof());
    for (auto& j : m.joints_) {
        if (j.kind != Joint::kRevolute) continue;
        j.variable =
            static_cast<int>(std::find(order.begin(), order.end(), j.name) - order.begin());
        m.lower_[j.variable] = j.lower;
        m.upper_[j.variable] = j.upper;
    }

    // Tips. None given (`--hand PATH.urdf`): the tree's leaf links, when there are four, in URDF
    // (parents before children) order.
    std::string all_links;
    for (const auto& l : m.links_) all_links += (all_links.empty() ? "" : ", ") + l.name;
    std::array<std::string, 4> tips = spec.tips;
    if (std::all_of(tips.begin(), tips.end(), [](const std::string& t) { return t.empty(); })) {
        std::vector<std::string> leaves;
        for (std::size_t l = 0; l < m.links_.size(); ++l) {
            bool parent = false;
            for (const auto& j : m.joints_) parent = parent || j.parent_link == static_cast<int>(l);
            if (!parent) leaves.push_back(m.links_[l].name);
        }
        std::string names;
        for (const std::string& n : leaves) names += (names.empty() ? "" : ", ") + n;
        // In the file's order of <link> elements (the tree's order is depth first).
        const std::vector<std::string> in_file = element_order_in_file(text, "link");
        const auto at = [&](const std::string& n) {
            return std::find(in_file.begin(), in_file.end(), n) - in_file.begin();
        };
        std::stable_sort(leaves.begin(), leaves.end(),
                         [&](const std::string& a, const std::string& b) { return at(a) < at(b); });
        if (leaves.size() != 4)
            throw InputError(path, "has " + std::to_string(leaves.size()) + " leaf links (" +
                                       names +
                                       "), not four, so its tips cannot be guessed; name them in "
                                       "the config: hand: {urdf: ..., tips: [a, b, c, d]}");
        for (int t = 0; t < 4; ++t) tips[t] = leaves[t];
    }
    for (int t = 0; t < 4; ++t) {
        const std::string& tip = tips[t];
        for (int u = 0; u < t; ++u)
            if (tips[u] == tip)
                throw InputError(path, "tip link '" + tip +
                                           "' is given twice; the four tips must "
                                           "be four distinct links");
        const auto it = link_index.find(tip);
        if (it == link_index.end())
            throw InputError(
                path, "tip link '" + tip + "' is not in the URDF; its links are " + all_links);
        const int li = it->second;
        m.tips_[t] = tip;
        m.tip_links_[t] = li;
        const Link& link = m.links_[li];
        const CollisionShape* sphere = nullptr;
        for (const auto& s : link.collision)
            if (s.kind == CollisionShape::kSphere) {
                sphere = &s;
                break;
            }
        m.tip_offsets_[t] =
            sphere ? Eigen::Vector3d(sphere->origin.translation()) : Eigen::Vector3d::Zero();
        if (spec.tip_radius > 0) {
            if (t == 0) m.tip_radius_ = spec.tip_radius;
        } else {
            if (!sphere)
                throw InputError(path, "tip link '" + tip +
                                           "' has no collision <sphere> and no "
                                           "tip_radius is given; give the tip radius");
            if (t == 0)
                m.tip_radius_ = sphere->radius;
            else
                m.tip_radius_ = std::min(m.tip_radius_, sphere->radius);
        }
        // The tip must move: at least one revolute joint between it and the root.
        bool moves = false;
        for (int j = link.parent_joint; j >= 0; j = m.links_[m.joints_[j].parent_link].parent_joint)
            moves = moves || m.joints_[j].kind == Joint::kRevolute;
        if (!moves)
            throw InputError(path, "tip link '" + tip + "' is not below the root link '" +
                                       m.links_[0].name + "' through any revolute joint");
    }

    // max_tip_distance: deterministic samples (a fixed-seed LCG) plus the range's corners-ish
    // postures; the largest tip-to-tip distance over them.
    std::uint64_t state = 0x9E3779B97F4A7C15ull;
    auto uniform = [&state]() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
    };
    Eigen::VectorXd q(m.dof());
    double best = 0;
    for (int s = 0; s < 4000; ++s) {
        for (int i = 0; i < m.dof(); ++i) {
            const double f = s < 3 ? 0.5 * s : uniform();
            q[i] = m.lower_[i] + f * (m.upper_[i] - m.lower_[i]);
        }
        std::array<Eigen::Vector3d, 4> tc;
        for (int t = 0; t < 4; ++t) tc[t] = m.tip_centre(t, Eigen::Isometry3d::Identity(), q);
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) best = std::max(best, (tc[a] - tc[b]).norm());
    }
    m.max_tip_distance_ = best;
    return m;
}

HandInfo HandModel::info() const {
    HandInfo h;
    h.name = name_;
    h.urdf = urdf_;
    h.joint_names = joint_names_;
    h.tips = tips_;
    h.tip_radius = tip_radius_;
    return h;
}

std::vector<Eigen::Isometry3d> HandModel::link_poses(const Eigen::Isometry3d& root,
                                                     const Eigen::VectorXd& q) const {
    std::vector<Eigen::Isometry3d> poses(links_.size());
    poses[0] = root;
    for (const auto& j : joints_) {  // parents before children
        Eigen::Isometry3d t = poses[j.parent_link] * j.origin;
        if (j.kind == Joint::kRevolute) t.rotate(Eigen::AngleAxisd(q[j.variable], j.axis));
        poses[j.child_link] = t;
    }
    return poses;
}

Eigen::Vector3d HandModel::tip_centre(int t, const Eigen::Isometry3d& root,
                                      const Eigen::VectorXd& q) const {
    // Walk from the tip up to the root, then compose downwards.
    int chain[64];
    int n = 0;
    for (int j = links_[tip_links_[t]].parent_joint; j >= 0 && n < 64;
         j = links_[joints_[j].parent_link].parent_joint)
        chain[n++] = j;
    Eigen::Isometry3d x = root;
    for (int k = n - 1; k >= 0; --k) {
        const Joint& j = joints_[chain[k]];
        x = x * j.origin;
        if (j.kind == Joint::kRevolute) x.rotate(Eigen::AngleAxisd(q[j.variable], j.axis));
    }
    return x * tip_offsets_[t];
}

}  // namespace fcgrasp::hand
