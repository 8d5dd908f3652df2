// HandSolver: finger assignment, palm pose and joints for four contacts, then collisions and the
// pre-grasp; recheck() verifies a written placement independently of how it was found.
//
// Method (issue 27):
//  1. Targets t_i = p_i − r·n_i: the tip sphere's centre that touches p_i from outside (n_i points
//     into the object).
//  2. Finger assignment: for each of the 24 permutations and each reference posture (open, mid,
//     closed: joints at fixed fractions of their ranges, abduction joints centred), a weighted
//     Kabsch fit (Kabsch 1976; Horn 1987) of the posture's tip centres (in the root frame) onto
//     the targets, plus its "pad directions" (tip centre → centroid of the tips) onto the n_i with
//     weight kDirWeight, so the fit prefers poses whose fingertips face the object rather than its
//     mirror. Assignments are ranked by their best residual; the best max_assignments are tried.
//  3. Starts per assignment: the postures in order of residual, then deterministic perturbations
//     (splitmix64 of the contacts, the seed, the assignment and the start: no global RNG).
//  4. Joint solve over palm pose (6) + all joints: Levenberg–Marquardt on the 12 tip-position
//     residuals, damped least squares step δ = Jᵀ(JJᵀ + λI)⁻¹e (Wampler 1986; Buss 2004 for the
//     survey), analytic Jacobian (revolute: axis × (tip − joint origin); palm translation: I,
//     palm rotation: −[tip − palm]×), joints projected onto their limits after each step with an
//     active set (a joint at a limit whose step points outward is frozen and the step
//     recomputed). Two stages: A (max_iterations/4) adds 12 soft rows kPadWeight·(n_i − R_tip·a_t)
//     that turn each fingertip's pad direction a_t toward its contact normal (task weighting as in
//     Chan & Dubey 1995 / Buss 2004), so the distal phalanges approach tip-first and stay off the
//     object; B (max_iterations) drops them and solves the positions alone. Stops when the
//     largest tip error < tip_tolerance; a start crawling (< 5% per step after 20 steps) while
//     10× off the tolerance is abandoned.
//  4b. Collision-aware IK (stage C, only when the configuration of stage B collides): LM on the
//     tip rows plus one-sided penalty rows. For each link box (grown by kPenMargin = 2 mm) and each
//     tip sphere (grown by 0.5 mm; samples within 4 mm of its own contact ignored), the obstacle
//     samples in it (the points; for triangles, their vertices plus interior samples ≤ 2.5 mm
//     apart, detail::obstacle_samples) and, for the table, the box corners: per sample the signed
//     distance s to the shape (inside: to the nearest face; outside: to the closest point), the
//     material point y (the sample projected onto the shape) and direction u; the deepest kPenCap
//     (6) per shape give rows kPenWeight·(margin − s) with Jacobian −kPenWeight·u·dy/dθ (the tip
//     chain Jacobian evaluated at y on that link). kPenWeight = 0.3 keeps the tips within tolerance
//     (they dominate the least squares). Stops when the tips are within tolerance and no sampled
//     penetration exceeds penetration/2; fails fast after kFailIt iterations when a tip is over
//     3·tolerance off or a sample over 3 mm deep. The final collision test below is the truth.
//  5. Collision (grasp configuration): every link's boxes and spheres against the obstacle points,
//     triangles and the table; the tip spheres too (the contact lies on the sphere's surface, at
//     depth ≈ 0). A shape collides when an obstacle is deeper than `penetration` in it.
//  6. Pre-grasp: the same palm pose, all joints re-solved (same LM, palm fixed) for tip centres at
//     t_i − pregrasp_distance·n_i within 2·tip_tolerance (a looser tolerance: the pre-grasp is an
//     approach waypoint, not a contact), and collision-free by the same test; the re-solve carries
//     the penalty rows too. When it fails, stage D solves grasp and pre-grasp together: one palm
//     pose (6) and both joint vectors (2 × dof), the stacked tip and penalty rows of both
//     configurations, so the palm moves to where both are reachable; the result is re-checked
//     (tips, collisions of both) before it is accepted.
// clearance (feasible placements only): the least box/sphere clearance over every collision
// shape of every link except the four tip links (their spheres touch the object by design); the
// distal phalanges' boxes are included. Exact below 5 cm (kClearanceCap), else reported as 5 cm.
// The first feasible placement in the deterministic order (assignment rank, start) is returned.
// When none is feasible the result carries the furthest cause reached (feasible > pregrasp >
// collision > limits > reach) with that attempt's configuration. kJointLimits: no clamped start
// reached the tips, but an unclamped solve (LM without the projection) from the first start of
// each of the two best assignments did, with a joint outside its limits.
#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>

#include "grasp/error.hpp"
#include "hand/hand.hpp"

namespace fcgrasp::hand {

namespace {

constexpr double kDirWeight = 0.02;      // metres per unit of pad-direction misfit in the Kabsch
constexpr double kTransScale = 0.1;      // palm translation unit in the LM (≈ a finger's lever)
constexpr double kPadWeight = 0.002;     // metres per unit of pad misdirection (stage A)
constexpr double kPadAlongFinger = 3.0;  // the pad direction's share along the finger
constexpr double kClearanceCap = 0.05;   // clearance is exact below 5 cm, else reported as 5 cm
constexpr double kLimitSlack = 1e-9;     // recheck's tolerance on joint limits
constexpr double kPenMargin = 0.002;     // penalty terms: boxes kept this far off the obstacles
constexpr double kPenWeight = 0.3;       // penalty rows' weight against the tip rows (metres/metre)
constexpr int kPenCap = 6;               // the deepest samples per shape that give penalty rows
constexpr int kPenPoints = kPenCap;      // capacity of a shape's sample list
constexpr double kTipMargin = 0.0005;    // penalty terms: the tip spheres' margin
constexpr double kOwnContact =
    0.004;                      // a tip sphere's penalty ignores samples this near its contact
constexpr int kFailIt = 5;      // penalty solves: after this many iterations, give up when
constexpr double kFailErr = 3;  //   a tip is more than kFailErr·tip_tolerance off
constexpr double kFailDepth = 0.003;  //   or a sample is deeper than this (metres)

std::uint64_t splitmix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

std::uint64_t bits(double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

}  // namespace

struct detail::SolverData {
    struct Posture {
        Eigen::VectorXd q;
        std::array<Eigen::Vector3d, 4> tip, dir;  // root frame
    };
    struct Shape {
        int link;
        CollisionShape shape;
        bool tip;  // a tip link's shape: excluded from `clearance`
    };
    std::array<std::vector<int>, 4> chain;  // joints root → tip
    std::array<Eigen::Vector3d, 4> pad;     // each tip's pad direction in its tip link's frame
    std::vector<Posture> postures;
    std::vector<Shape> shapes;  // tip spheres first, then the rest (early exits)
    struct Pen {                // a shape of the penalty terms
        int link;
        Eigen::Isometry3d origin;
        Eigen::Vector3d half;  // boxes
        double radius;         // tip spheres
        int tip;               // the tip index for a tip sphere, else -1
    };
    std::vector<Pen> pen;
    std::vector<std::vector<int>> link_revs;  // per link: the revolute joints root → link
    std::vector<std::array<int, 4>> perms;
};

namespace {

using Data = detail::SolverData;

Data::Posture make_posture(const HandModel& m, const Eigen::VectorXd& q) {
    Data::Posture p;
    p.q = q;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int t = 0; t < 4; ++t) {
        p.tip[t] = m.tip_centre(t, Eigen::Isometry3d::Identity(), q);
        c += p.tip[t] / 4;
    }
    for (int t = 0; t < 4; ++t) {
        const Eigen::Vector3d d = c - p.tip[t];
        p.dir[t] = d.norm() > 1e-9 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::UnitZ();
    }
    return p;
}

std::shared_ptr<const Data> build_data(const HandModel& m) {
    auto d = std::make_shared<Data>();
    for (int t = 0; t < 4; ++t) {
        std::vector<int> ch;
        for (int j = m.links()[m.tip_links()[t]].parent_joint; j >= 0;
             j = m.links()[m.joints()[j].parent_link].parent_joint)
            ch.push_back(j);
        std::reverse(ch.begin(), ch.end());
        d->chain[t] = ch;
    }
    // Reference postures: open, mid, closed; joints whose range straddles 0 symmetrically
    // (abduction, e.g. Allegro's joint_0/4/8) stay at the range's centre.
    for (double f : {0.45, 0.25, 0.65}) {
        Eigen::VectorXd q(m.dof());
        for (int i = 0; i < m.dof(); ++i) {
            const double lo = m.lower()[i], hi = m.upper()[i];
            const bool abduction = lo < 0 && hi > 0 && std::abs(lo + hi) < 0.2 * (hi - lo);
            q[i] = abduction ? 0.5 * (lo + hi) : lo + f * (hi - lo);
        }
        d->postures.push_back(make_posture(m, q));
    }
    // The pads: where a fingertip touches in a precision grasp. Flexing the chain's last revolute
    // joint moves the tip along axis × lever (the pad's side); the tip points along the lever.
    // The pad direction is flex + kPadAlongFinger·lever (≈ 72° from the pad side toward the
    // finger's axis): measured on the 6 cm sphere, a fingertip-on pad (kPadAlongFinger = 3)
    // gave 70 of 200 feasible where the pad side alone (0) gave 0 and no pad term 1; the distal
    // box (27.5 mm wide, wider than the 24 mm tip sphere) must stay off the object.
    {
        const auto& P = d->postures[0];
        const auto poses = m.link_poses(Eigen::Isometry3d::Identity(), P.q);
        for (int t = 0; t < 4; ++t) {
            const Joint* last = nullptr;
            for (int j : d->chain[t])
                if (m.joints()[j].kind == Joint::kRevolute) last = &m.joints()[j];
            const Eigen::Isometry3d& jl = poses[last->child_link];
            const Eigen::Vector3d tip = m.tip_centre(t, Eigen::Isometry3d::Identity(), P.q);
            const Eigen::Vector3d lever = tip - jl.translation();
            Eigen::Vector3d v = (jl.linear() * last->axis).cross(lever);
            if (v.norm() > 1e-9 && lever.norm() > 1e-9)
                v = v.normalized() + kPadAlongFinger * lever.normalized();
            if (v.norm() < 1e-9) v = P.dir[t];
            d->pad[t] = poses[m.tip_links()[t]].linear().transpose() * v.normalized();
        }
    }
    // The tips' spheres: the model's tip radius at the tip offset (the contact geometry).
    for (int t = 0; t < 4; ++t) {
        CollisionShape s;
        s.kind = CollisionShape::kSphere;
        s.origin = Eigen::Isometry3d::Identity();
        s.origin.translation() = m.tip_offset(t);
        s.radius = m.tip_radius();
        d->shapes.push_back({m.tip_links()[t], s, true});
    }
    for (int l = 0; l < static_cast<int>(m.links().size()); ++l) {
        const bool tip =
            std::find(m.tip_links().begin(), m.tip_links().end(), l) != m.tip_links().end();
        for (const auto& s : m.links()[l].collision) {
            if (tip && s.kind == CollisionShape::kSphere) continue;  // replaced above
            d->shapes.push_back({l, s, tip});
        }
    }
    d->link_revs.assign(m.links().size(), {});
    for (const auto& jt : m.joints()) {  // parents before children
        auto revs = jt.parent_link >= 0 ? d->link_revs[jt.parent_link] : std::vector<int>{};
        if (jt.kind == Joint::kRevolute) revs.push_back(static_cast<int>(&jt - &m.joints()[0]));
        d->link_revs[jt.child_link] = revs;
    }
    for (const auto& s : d->shapes) {
        int tip = -1;
        if (s.tip && s.shape.kind == CollisionShape::kSphere)
            for (int t = 0; t < 4; ++t)
                if (m.tip_links()[t] == s.link) tip = t;
        if (s.shape.kind == CollisionShape::kSphere && tip < 0)
            continue;  // no such shape in the URDFs used
        d->pen.push_back({s.link, s.shape.origin, 0.5 * s.shape.size, s.shape.radius, tip});
    }
    std::array<int, 4> p{{0, 1, 2, 3}};
    do d->perms.push_back(p);
    while (std::next_permutation(p.begin(), p.end()));
    return d;
}

// Weighted Kabsch: the rotation R and translation t minimising
// Σ|R s_i + t − d_i|² + w²Σ|R a_i − b_i|²; returns the residual (root-mean-square, metres).
double kabsch(const std::array<Eigen::Vector3d, 4>& s, const std::array<Eigen::Vector3d, 4>& a,
              const std::array<Eigen::Vector3d, 4>& d, const std::array<Eigen::Vector3d, 4>& b,
              Eigen::Matrix3d& R, Eigen::Vector3d& t) {
    Eigen::Vector3d cs = Eigen::Vector3d::Zero(), cd = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) {
        cs += s[i] / 4;
        cd += d[i] / 4;
    }
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    const double w2 = kDirWeight * kDirWeight;
    for (int i = 0; i < 4; ++i) {
        H += (s[i] - cs) * (d[i] - cd).transpose();
        H += w2 * a[i] * b[i].transpose();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    R = svd.matrixV() * D * svd.matrixU().transpose();
    t = cd - R * cs;
    double r = 0;
    for (int i = 0; i < 4; ++i)
        r += (R * s[i] + t - d[i]).squaredNorm() + w2 * (R * a[i] - b[i]).squaredNorm();
    return std::sqrt(r / 4);
}

// The Kabsch fit of a posture's tips (tip f[i] on contact i) and pad directions to the targets.
template <class Posture, class Perm>
double fit_posture(const Posture& P, const Perm& f, const std::array<Eigen::Vector3d, 4>& target,
                   const std::array<Eigen::Vector3d, 4>& n, Eigen::Matrix3d& R,
                   Eigen::Vector3d& t) {
    std::array<Eigen::Vector3d, 4> tips, dirs;
    for (int i = 0; i < 4; ++i) {
        tips[i] = P.tip[f[i]];
        dirs[i] = P.dir[f[i]];
    }
    return kabsch(tips, dirs, target, n, R, t);
}

// The solver's scratch: forward kinematics of every link, the stacked residuals and Jacobian.
struct Work {
    int rows = 0;
    Eigen::MatrixXd J, Jt;  // rows × (6 + dof): current and trial
    Eigen::VectorXd e, et;
    Eigen::VectorXd delta, qt, g;
    Eigen::MatrixXd A;
    std::vector<char> frozen;
    std::vector<Eigen::Isometry3d> poses;      // links
    std::vector<Eigen::Vector3d> jaxis, jorg;  // joints (world), revolute ones meaningful
    std::vector<Eigen::Vector3d> buf;          // obstacle samples of one shape
    std::array<double, 4> tip_err{};
    double depth = 0;  // the deepest sampled penetration of any shape (metres, >= 0)
    Work(int dof, int links, int joints, int max_rows)
        : J(max_rows, 6 + dof),
          Jt(max_rows, 6 + dof),
          e(max_rows),
          et(max_rows),
          delta(6 + dof),
          qt(dof),
          g(6 + dof),
          A(6 + dof, 6 + dof),
          frozen(6 + dof),
          poses(links),
          jaxis(joints),
          jorg(joints) {}
};

// What one solve minimises besides the tips: the pads (stage A) and the penalty terms.
struct Terms {
    double pad_weight = 0;
    const std::array<Eigen::Vector3d, 4>* normal = nullptr;
    const Obstacles* obs = nullptr;                           // penalty terms when set
    const std::array<Eigen::Vector3d, 4>* contact = nullptr;  // the tips' own contacts
    double margin = kPenMargin;
};

void forward(const HandModel& m, const Eigen::Quaterniond& rot, const Eigen::Vector3d& pos,
             const Eigen::VectorXd& q, Work& w) {
    Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
    root.linear() = rot.toRotationMatrix();
    root.translation() = pos;
    w.poses[0] = root;
    const auto& js = m.joints();
    for (std::size_t j = 0; j < js.size(); ++j) {
        const Joint& jt = js[j];
        Eigen::Isometry3d x = w.poses[jt.parent_link] * jt.origin;
        if (jt.kind == Joint::kRevolute) {
            w.jaxis[j] = x.linear() * jt.axis;
            w.jorg[j] = x.translation();
            x.rotate(Eigen::AngleAxisd(q[jt.variable], jt.axis));
        }
        w.poses[jt.child_link] = x;
    }
}

// One Jacobian row: u · d y/d(palm, joints) for a point y rigidly on link `link`, times `s`.
void point_row(const HandModel& m, const Data& d, const Work& w, const Eigen::Vector3d& pos,
               int link, const Eigen::Vector3d& y, const Eigen::Vector3d& u, double s,
               Eigen::MatrixXd& J, int row) {
    J.block<1, 3>(row, 0) = (s * kTransScale) * u.transpose();
    J.block<1, 3>(row, 3) = s * (y - pos).cross(u).transpose();
    for (int j : d.link_revs[link])
        J(row, 6 + m.joints()[j].variable) += s * w.jaxis[j].dot((y - w.jorg[j]).cross(u));
}

// Residuals e = target − f and the Jacobian df/d(palm, joints) into (e, J): the 12 tip rows, the
// pad rows (stage A), and the one-sided penalty rows (see the file comment). Returns Σe².
double evaluate(const HandModel& m, const Data& d, const std::array<int, 4>& fingers,
                const std::array<Eigen::Vector3d, 4>& target, const Eigen::Quaterniond& rot,
                const Eigen::Vector3d& pos, const Eigen::VectorXd& q, const Terms& terms, Work& w,
                Eigen::VectorXd& e, Eigen::MatrixXd& J) {
    forward(m, rot, pos, q, w);
    const int maxr = static_cast<int>(e.size());
    int row = 0;
    J.setZero();
    for (int i = 0; i < 4; ++i) {
        const int t = fingers[i], L = m.tip_links()[t];
        const Eigen::Isometry3d& x = w.poses[L];
        const Eigen::Vector3d tip = x * m.tip_offset(t);
        e.segment<3>(row) = target[i] - tip;
        w.tip_err[i] = e.segment<3>(row).norm();
        for (int k = 0; k < 3; ++k)
            point_row(m, d, w, pos, L, tip, Eigen::Vector3d::Unit(k), 1.0, J, row + k);
        row += 3;
    }
    if (terms.pad_weight > 0 && terms.normal) {
        const double pw = terms.pad_weight;
        for (int i = 0; i < 4; ++i) {
            const int t = fingers[i], L = m.tip_links()[t];
            const Eigen::Vector3d u = w.poses[L].linear() * d.pad[t];
            e.segment<3>(row) = pw * ((*terms.normal)[i] - u);
            // d(R a)/dθ = axis × (R a); the palm's rotation: ω × (R a) = −[R a]× ω.
            J.block<3, 3>(row, 3) << 0, u.z(), -u.y(), -u.z(), 0, u.x(), u.y(), -u.x(), 0;
            J.block<3, 3>(row, 3) *= pw;
            for (int j : d.link_revs[L])
                J.block<3, 1>(row, 6 + m.joints()[j].variable) += pw * w.jaxis[j].cross(u);
            row += 3;
        }
    }
    w.depth = 0;
    if (terms.obs) {
        const double mu = terms.margin, wp = kPenWeight;
        Eigen::Vector4d table;
        const bool has_table = detail::obstacle_table(*terms.obs, table);
        // The deepest kPenPoints samples per shape: (s, material point y, direction u).
        struct Hit {
            double s;
            Eigen::Vector3d y, u;
        };
        std::array<Hit, kPenPoints> hits;
        for (const auto& ps : d.pen) {
            const Eigen::Isometry3d X = w.poses[ps.link] * ps.origin;
            const Eigen::Matrix3d R = X.linear();
            const Eigen::Vector3d c = X.translation();
            int nh = 0;
            auto add = [&](double s, const Eigen::Vector3d& y, const Eigen::Vector3d& u) {
                if (nh < kPenCap) {
                    hits[nh++] = {s, y, u};
                } else {
                    int worst = 0;
                    for (int k = 1; k < nh; ++k)
                        if (hits[k].s > hits[worst].s) worst = k;
                    if (s < hits[worst].s) hits[worst] = {s, y, u};
                }
            };
            const double smu = ps.tip >= 0 ? kTipMargin : mu;
            Eigen::Vector3d ext;
            if (ps.tip >= 0)
                ext.setConstant(ps.radius + smu);
            else
                ext = R.cwiseAbs() * (ps.half + Eigen::Vector3d::Constant(smu));
            w.buf.clear();
            detail::obstacle_samples(*terms.obs, c - ext, c + ext, w.buf);
            const Eigen::Vector3d* own = nullptr;
            if (ps.tip >= 0 && terms.contact)
                for (int i = 0; i < 4; ++i)
                    if (fingers[i] == ps.tip) own = &(*terms.contact)[i];
            for (const auto& p : w.buf) {
                if (ps.tip >= 0) {
                    if (own && (p - *own).squaredNorm() < kOwnContact * kOwnContact) continue;
                    const Eigen::Vector3d v = p - c;
                    const double dist = v.norm();
                    const double s = dist - ps.radius;
                    if (s >= smu || dist < 1e-9) continue;
                    const Eigen::Vector3d u = v / dist;
                    add(s, c + ps.radius * u, u);
                    continue;
                }
                const Eigen::Vector3d dl = R.transpose() * (p - c);
                const Eigen::Vector3d qd = dl.cwiseAbs() - ps.half;
                if (qd.maxCoeff() >= smu) continue;
                Eigen::Vector3d yl, ul;
                double s;
                if (qd.maxCoeff() > 0) {  // outside, within the margin: the closest box point
                    yl = dl.cwiseMax(-ps.half).cwiseMin(ps.half);
                    const Eigen::Vector3d v = dl - yl;
                    s = v.norm();
                    if (s >= smu || s < 1e-12) continue;
                    ul = v / s;
                } else {  // inside: the nearest face
                    int k;
                    s = qd.maxCoeff(&k);
                    const double sg = dl[k] < 0 ? -1.0 : 1.0;
                    ul = sg * Eigen::Vector3d::Unit(k);
                    yl = dl;
                    yl[k] = sg * ps.half[k];
                }
                add(s, X * yl, R * ul);
            }
            if (has_table) {
                const Eigen::Vector3d tn = table.head<3>();
                if (ps.tip >= 0) {
                    const double s = tn.dot(c) + table[3] - ps.radius;
                    if (s < smu) add(s, c - ps.radius * tn, -tn);
                } else {
                    for (int k = 0; k < 8; ++k) {
                        const Eigen::Vector3d yl((k & 1 ? 1 : -1) * ps.half.x(),
                                                 (k & 2 ? 1 : -1) * ps.half.y(),
                                                 (k & 4 ? 1 : -1) * ps.half.z());
                        const Eigen::Vector3d y = X * yl;
                        const double s = tn.dot(y) + table[3];
                        if (s < smu) add(s, y, -tn);
                    }
                }
            }
            // Rows: f = s (the obstacle's signed distance from the shape along u), target smu;
            // ds/dθ = −u · dy/dθ (the obstacle is fixed, the material point y moves).
            for (int k = 0; k < nh && row < maxr; ++k) {
                e[row] = wp * (smu - hits[k].s);
                point_row(m, d, w, pos, ps.link, hits[k].y, hits[k].u, -wp, J, row);
                w.depth = std::max(w.depth, -hits[k].s);
                ++row;
            }
        }
    }
    w.rows = row;
    return e.head(row).squaredNorm();
}

double max_tip(const Work& w) {
    return std::max(std::max(w.tip_err[0], w.tip_err[1]), std::max(w.tip_err[2], w.tip_err[3]));
}

// Levenberg–Marquardt / damped least squares (see the file comment). Returns the final largest
// tip error; rot, pos, q hold the final state, w.depth the deepest sampled penetration there.
double solve_lm(const HandModel& m, const Data& d, const std::array<int, 4>& fingers,
                const std::array<Eigen::Vector3d, 4>& target, Eigen::Quaterniond& rot,
                Eigen::Vector3d& pos, Eigen::VectorXd& q, bool palm_free, bool clamp,
                int iterations, double tol, Work& w, const Terms& terms = {},
                double depth_tol = 0) {
    const bool pads = terms.pad_weight > 0 && terms.normal;
    const int dof = m.dof(), nv = 6 + dof;
    if (clamp) q = q.cwiseMax(m.lower()).cwiseMin(m.upper());
    double sse = evaluate(m, d, fingers, target, rot, pos, q, terms, w, w.e, w.J);
    int rows = w.rows;
    double err = max_tip(w), depth = w.depth;
    double lambda = 1e-4;
    auto done = [&] { return !pads && err < tol && (!terms.obs || depth <= depth_tol); };
    for (int it = 0; it < iterations && !done(); ++it) {
        std::fill(w.frozen.begin(), w.frozen.end(), 0);
        if (!palm_free)
            for (int k = 0; k < 6; ++k) w.frozen[k] = 1;
        const auto Jr = w.J.topRows(rows);
        const Eigen::MatrixXd H = Jr.transpose() * Jr;
        const Eigen::VectorXd grad = Jr.transpose() * w.e.head(rows);
        // Active set: up to 3 passes freezing joints pushed against their limits.
        for (int pass = 0; pass < 3; ++pass) {
            // δ = (JᵀJ + λI)⁻¹ Jᵀe (= Jᵀ(JJᵀ + λI)⁻¹e) over the free variables.
            w.A = H;
            w.g = grad;
            for (int k = 0; k < nv; ++k) {
                if (w.frozen[k]) {
                    w.A.row(k).setZero();
                    w.A.col(k).setZero();
                    w.A(k, k) = 1;
                    w.g[k] = 0;
                } else {
                    w.A(k, k) += lambda;
                }
            }
            w.delta = w.A.ldlt().solve(w.g);
            if (!clamp) break;
            bool changed = false;
            for (int v = 0; v < dof; ++v) {
                if (w.frozen[6 + v]) continue;
                const double dv = w.delta[6 + v];
                if ((q[v] <= m.lower()[v] + 1e-12 && dv < 0) ||
                    (q[v] >= m.upper()[v] - 1e-12 && dv > 0)) {
                    w.frozen[6 + v] = 1;
                    changed = true;
                }
            }
            if (!changed) break;
        }
        // Trust region: no joint or palm angle moves more than 0.4 rad in one step.
        const double biggest = w.delta.tail(nv - 3).cwiseAbs().maxCoeff();
        if (biggest > 0.4) w.delta *= 0.4 / biggest;
        w.qt = q + w.delta.tail(dof);
        if (clamp) w.qt = w.qt.cwiseMax(m.lower()).cwiseMin(m.upper());
        const Eigen::Vector3d pt = pos + kTransScale * w.delta.head<3>();
        const Eigen::Vector3d om = w.delta.segment<3>(3);
        const double ang = om.norm();
        Eigen::Quaterniond rt = rot;
        if (ang > 1e-15) rt = Eigen::Quaterniond(Eigen::AngleAxisd(ang, om / ang)) * rot;
        rt.normalize();
        const double sse_t = evaluate(m, d, fingers, target, rt, pt, w.qt, terms, w, w.et, w.Jt);
        if (sse_t < sse) {
            const double sse_before = sse;
            q = w.qt;
            pos = pt;
            rot = rt;
            sse = sse_t;
            rows = w.rows;
            std::swap(w.e, w.et);
            w.J.swap(w.Jt);
            err = max_tip(w);
            depth = w.depth;
            lambda = std::max(lambda * 0.3, 1e-12);
            if (pads && sse_t > sse_before * (1 - 1e-3)) break;  // converged enough
            // Stage B gives up on a start that crawls far from the tolerance.
            if (!pads && it >= 20 && err > 10 * tol && sse_t > sse_before * 0.95) break;
            // With penalty rows: fail fast when far off after kFailIt iterations.
            if (terms.obs && it >= kFailIt && (err > kFailErr * tol || depth > kFailDepth)) break;
        } else {
            lambda *= 10;
            if (lambda > 10) break;  // stalled: a local minimum or the limits
        }
    }
    w.depth = depth;
    return err;
}

// The grasp and its pre-grasp solved together (stage D, when the pre-grasp alone fails): one palm
// pose, two joint vectors (q, qp), the stacked rows of both (tips to target / pre_target, penalty
// rows of both configurations); the same damped steps, limits and trust region as solve_lm.
// Returns true when both reach their tolerances with no sampled penetration above depth_tol.
bool solve_joint(const HandModel& m, const Data& d, const std::array<int, 4>& fingers,
                 const std::array<Eigen::Vector3d, 4>& target,
                 const std::array<Eigen::Vector3d, 4>& pre_target, Eigen::Quaterniond& rot,
                 Eigen::Vector3d& pos, Eigen::VectorXd& q, Eigen::VectorXd& qp, int iterations,
                 double tol, double depth_tol, Work& w, Work& w2, const Terms& terms) {
    const int dof = m.dof(), nv = 6 + 2 * dof;
    Eigen::MatrixXd Jc, Jct;
    Eigen::VectorXd ec, ect;
    double err = 0, perr = 0, depth = 0;
    auto eval = [&](const Eigen::Quaterniond& r_, const Eigen::Vector3d& p_,
                    const Eigen::VectorXd& q_, const Eigen::VectorXd& qp_, Eigen::VectorXd& e_,
                    Eigen::MatrixXd& J_, double& er, double& pr, double& dp) {
        const double s1 = evaluate(m, d, fingers, target, r_, p_, q_, terms, w, w.e, w.J);
        er = max_tip(w);
        dp = w.depth;
        const double s2 = evaluate(m, d, fingers, pre_target, r_, p_, qp_, terms, w2, w2.e, w2.J);
        pr = max_tip(w2);
        dp = std::max(dp, w2.depth);
        const int r1 = w.rows, r2 = w2.rows;
        J_.setZero(r1 + r2, nv);
        e_.resize(r1 + r2);
        J_.block(0, 0, r1, 6 + dof) = w.J.topRows(r1);
        J_.block(r1, 0, r2, 6) = w2.J.block(0, 0, r2, 6);
        J_.block(r1, 6 + dof, r2, dof) = w2.J.block(0, 6, r2, dof);
        e_.head(r1) = w.e.head(r1);
        e_.tail(r2) = w2.e.head(r2);
        return s1 + s2;
    };
    q = q.cwiseMax(m.lower()).cwiseMin(m.upper());
    qp = qp.cwiseMax(m.lower()).cwiseMin(m.upper());
    double sse = eval(rot, pos, q, qp, ec, Jc, err, perr, depth);
    double lambda = 1e-4;
    std::vector<char> frozen(nv);
    Eigen::VectorXd delta(nv), lo(2 * dof), hi(2 * dof), x(2 * dof);
    lo << m.lower(), m.lower();
    hi << m.upper(), m.upper();
    auto done = [&] { return err < tol && perr < 2 * tol && depth <= depth_tol; };
    for (int it = 0; it < iterations && !done(); ++it) {
        std::fill(frozen.begin(), frozen.end(), 0);
        x << q, qp;
        const Eigen::MatrixXd H = Jc.transpose() * Jc;
        const Eigen::VectorXd grad = Jc.transpose() * ec;
        for (int pass = 0; pass < 3; ++pass) {
            Eigen::MatrixXd A = H;
            Eigen::VectorXd g = grad;
            for (int k = 0; k < nv; ++k) {
                if (frozen[k]) {
                    A.row(k).setZero();
                    A.col(k).setZero();
                    A(k, k) = 1;
                    g[k] = 0;
                } else {
                    A(k, k) += lambda;
                }
            }
            delta = A.ldlt().solve(g);
            bool changed = false;
            for (int v = 0; v < 2 * dof; ++v) {
                if (frozen[6 + v]) continue;
                const double dv = delta[6 + v];
                if ((x[v] <= lo[v] + 1e-12 && dv < 0) || (x[v] >= hi[v] - 1e-12 && dv > 0)) {
                    frozen[6 + v] = 1;
                    changed = true;
                }
            }
            if (!changed) break;
        }
        const double biggest = delta.tail(nv - 3).cwiseAbs().maxCoeff();
        if (biggest > 0.4) delta *= 0.4 / biggest;
        const Eigen::VectorXd xt = (x + delta.tail(2 * dof)).cwiseMax(lo).cwiseMin(hi);
        const Eigen::VectorXd qt = xt.head(dof), qpt = xt.tail(dof);
        const Eigen::Vector3d pt = pos + kTransScale * delta.head<3>();
        const Eigen::Vector3d om = delta.segment<3>(3);
        const double ang = om.norm();
        Eigen::Quaterniond rt = rot;
        if (ang > 1e-15) rt = Eigen::Quaterniond(Eigen::AngleAxisd(ang, om / ang)) * rot;
        rt.normalize();
        double et_, pt_, dt_;
        const double sse_t = eval(rt, pt, qt, qpt, ect, Jct, et_, pt_, dt_);
        if (sse_t < sse) {
            const double before = sse;
            rot = rt;
            pos = pt;
            q = qt;
            qp = qpt;
            sse = sse_t;
            std::swap(ec, ect);
            Jc.swap(Jct);
            err = et_;
            perr = pt_;
            depth = dt_;
            lambda = std::max(lambda * 0.3, 1e-12);
            if (it >= 20 && std::max(err, perr) > 10 * tol && sse_t > before * 0.95) break;
        } else {
            lambda *= 10;
            if (lambda > 10) break;
        }
    }
    return done();
}

// The deepest penetration of the hand at `poses` and the shape where it is; true when no
// obstacle is deeper than `penetration` in any shape.
bool collision_free(const Data& d, const Obstacles& o, const std::vector<Eigen::Isometry3d>& poses,
                    double penetration, int* which = nullptr, double* depth = nullptr) {
    for (int k = 0; k < static_cast<int>(d.shapes.size()); ++k) {
        const auto& s = d.shapes[k];
        const Eigen::Isometry3d x = poses[s.link] * s.shape.origin;
        // limit −penetration: only deeper obstacles need exact depths (the queries' early exits).
        const double c = s.shape.kind == CollisionShape::kBox
                             ? o.box_clearance(x, s.shape.size, -penetration)
                             : o.sphere_clearance(x.translation(), s.shape.radius, -penetration);
        if (c < -penetration) {
            if (which) *which = k;
            if (depth) *depth = -c;
            return false;
        }
    }
    return true;
}

double clearance_of(const Data& d, const Obstacles& o,
                    const std::vector<Eigen::Isometry3d>& poses) {
    double best = kClearanceCap;
    for (const auto& s : d.shapes) {
        if (s.tip) continue;
        const Eigen::Isometry3d x = poses[s.link] * s.shape.origin;
        best = std::min(best, s.shape.kind == CollisionShape::kBox
                                  ? o.box_clearance(x, s.shape.size, best)
                                  : o.sphere_clearance(x.translation(), s.shape.radius, best));
    }
    return best;
}

Eigen::Isometry3d root_pose(const Eigen::Quaterniond& rot, const Eigen::Vector3d& pos) {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    x.linear() = rot.normalized().toRotationMatrix();
    x.translation() = pos;
    return x;
}

int rank_of(HandPlacement::Cause c) {
    switch (c) {
        case HandPlacement::kFeasible:
            return 4;
        case HandPlacement::kPregrasp:
            return 3;
        case HandPlacement::kCollision:
            return 2;
        case HandPlacement::kJointLimits:
            return 1;
        default:
            return 0;
    }
}

}  // namespace

HandSolver::HandSolver(std::shared_ptr<const HandModel> model,
                       std::shared_ptr<const Obstacles> obstacles, SolverParams params)
    : model_(std::move(model)), obstacles_(std::move(obstacles)), params_(params) {
    if (!model_) throw InputError("hand", "no hand model given");
    if (!obstacles_) obstacles_ = std::make_shared<Obstacles>();
    if (!(params_.tip_tolerance > 0))
        throw InputError("tip_tolerance", "must be > 0 (metres), e.g. 1e-3");
    if (!(params_.penetration >= 0))
        throw InputError("penetration", "must be >= 0 (metres), e.g. 1e-3");
    if (!(params_.pregrasp_distance >= 0))
        throw InputError("pregrasp_distance", "must be >= 0 (metres), e.g. 0.02");
    if (params_.max_assignments < 1 || params_.max_assignments > 24)
        throw InputError("max_assignments", "must be in [1, 24]");
    if (params_.starts_per_assignment < 1)
        throw InputError("starts_per_assignment", "must be >= 1");
    if (params_.max_iterations < 1) throw InputError("max_iterations", "must be >= 1");
    data_ = build_data(*model_);
}

HandPlacement HandSolver::solve(const std::array<Eigen::Vector3d, 4>& p,
                                const std::array<Eigen::Vector3d, 4>& n_in) const {
    const HandModel& m = *model_;
    const Data& d = *data_;
    const Obstacles& obs = *obstacles_;
    const double r = m.tip_radius(), tol = params_.tip_tolerance;
    std::array<Eigen::Vector3d, 4> n, target, pre_target;
    std::uint64_t h = splitmix(params_.seed);
    for (int i = 0; i < 4; ++i) {
        const double len = n_in[i].norm();
        if (!p[i].allFinite() || !n_in[i].allFinite() || len < 1e-12)
            throw InputError("contacts", "contact " + std::to_string(i) +
                                             " has a non-finite position or a zero normal");
        n[i] = n_in[i] / len;
        target[i] = p[i] - r * n[i];
        pre_target[i] = target[i] - params_.pregrasp_distance * n[i];
        for (int k = 0; k < 3; ++k) h = splitmix(h ^ bits(p[i][k]) ^ (bits(n[i][k]) << 1));
    }

    // 2. Rank the assignments by their best posture fit.
    struct Fit {
        int perm;
        double residual;
        std::vector<std::pair<double, int>> postures;  // (residual, posture)
    };
    std::vector<Fit> fits;
    fits.reserve(d.perms.size());
    for (int a = 0; a < static_cast<int>(d.perms.size()); ++a) {
        const auto& f = d.perms[a];
        Fit fit{a, 1e300, {}};
        for (int k = 0; k < static_cast<int>(d.postures.size()); ++k) {
            Eigen::Matrix3d R;
            Eigen::Vector3d t;
            const double res = fit_posture(d.postures[k], f, target, n, R, t);
            fit.postures.push_back({res, k});
            fit.residual = std::min(fit.residual, res);
        }
        std::sort(fit.postures.begin(), fit.postures.end());
        fits.push_back(std::move(fit));
    }
    std::stable_sort(fits.begin(), fits.end(),
                     [](const Fit& x, const Fit& y) { return x.residual < y.residual; });

    Work w(m.dof(), static_cast<int>(m.links().size()), static_cast<int>(m.joints().size()),
           24 + static_cast<int>(d.pen.size()) * kPenPoints);
    Work w2(m.dof(), static_cast<int>(m.links().size()), static_cast<int>(m.joints().size()),
            24 + static_cast<int>(d.pen.size()) * kPenPoints);
    Terms pads;
    pads.pad_weight = kPadWeight;
    pads.normal = &n;
    Terms pen;
    pen.obs = &obs;
    pen.contact = &p;
    const double depth_tol = 0.5 * params_.penetration;
    HandPlacement best;
    best.cause = HandPlacement::kReach;
    best.tip_error = 1e300;
    auto record = [&](HandPlacement::Cause cause, const std::array<int, 4>& f,
                      const Eigen::Quaterniond& rot, const Eigen::Vector3d& pos,
                      const Eigen::VectorXd& q, double err, const Eigen::VectorXd* pre) {
        const bool better = rank_of(cause) > rank_of(best.cause) ||
                            (rank_of(cause) == rank_of(best.cause) && best.joints.empty()) ||
                            (cause == HandPlacement::kReach &&
                             best.cause == HandPlacement::kReach && err < best.tip_error);
        if (!better) return;
        best.cause = cause;
        best.fingers = f;
        const Eigen::Quaterniond rq = rot.normalized();
        best.palm_pose = {pos.x(), pos.y(), pos.z(), rq.x(), rq.y(), rq.z(), rq.w()};
        best.joints.assign(q.data(), q.data() + q.size());
        if (pre)
            best.pregrasp_joints.assign(pre->data(), pre->data() + pre->size());
        else
            best.pregrasp_joints.clear();
        best.tip_error = err;
    };

    struct Start {
        std::array<int, 4> fingers;
        Eigen::Quaterniond rot;
        Eigen::Vector3d pos;
        Eigen::VectorXd q;
    };
    auto make_start = [&](const Fit& fit, int s) {
        const auto& f = d.perms[fit.perm];
        Data::Posture P;
        const int np = static_cast<int>(fit.postures.size());
        if (s < np) {
            P = d.postures[fit.postures[s].second];
        } else {
            // A deterministic perturbation of the best posture: ±15% of each joint's range.
            std::uint64_t g = splitmix(h ^ (static_cast<std::uint64_t>(fit.perm) << 32) ^
                                       static_cast<std::uint64_t>(s));
            Eigen::VectorXd q = d.postures[fit.postures[0].second].q;
            for (int v = 0; v < m.dof(); ++v) {
                g = splitmix(g);
                const double u = static_cast<double>(g >> 11) * (1.0 / 9007199254740992.0);
                q[v] += (u - 0.5) * 0.3 * (m.upper()[v] - m.lower()[v]);
            }
            q = q.cwiseMax(m.lower()).cwiseMin(m.upper());
            P = make_posture(m, q);
        }
        Eigen::Matrix3d R;
        Eigen::Vector3d t;
        fit_posture(P, f, target, n, R, t);
        return Start{f, Eigen::Quaterniond(R), t, P.q};
    };

    const int na = std::min<int>(params_.max_assignments, static_cast<int>(fits.size()));
    for (int a = 0; a < na; ++a) {
        for (int s = 0; s < params_.starts_per_assignment; ++s) {
            Start st = make_start(fits[a], s);
            // Stage A: positions plus the soft pad rows (fingertip pads toward the normals, so
            // the distal boxes stay off the object); stage B: positions only, to tolerance.
            solve_lm(m, d, st.fingers, target, st.rot, st.pos, st.q, true, true,
                     std::max(1, params_.max_iterations / 4), tol, w, pads);
            double err = solve_lm(m, d, st.fingers, target, st.rot, st.pos, st.q, true, true,
                                  params_.max_iterations, tol, w);
            if (err >= tol) {
                record(HandPlacement::kReach, st.fingers, st.rot, st.pos, st.q, err, nullptr);
                continue;
            }
            if (!collision_free(d, obs, m.link_poses(root_pose(st.rot, st.pos), st.q),
                                params_.penetration)) {
                // Stage C: the tips reached but the links penetrate: tips plus penalty rows.
                record(HandPlacement::kCollision, st.fingers, st.rot, st.pos, st.q, err, nullptr);
                err = solve_lm(m, d, st.fingers, target, st.rot, st.pos, st.q, true, true,
                               params_.max_iterations, tol, w, pen, depth_tol);
                if (err >= tol ||
                    !collision_free(d, obs, m.link_poses(root_pose(st.rot, st.pos), st.q),
                                    params_.penetration))
                    continue;
            }
            const Eigen::Isometry3d root = root_pose(st.rot, st.pos);
            const auto poses = m.link_poses(root, st.q);
            // 6. Pre-grasp: palm fixed, all joints, targets pulled back along −n.
            Eigen::VectorXd qp = st.q;
            Eigen::Quaterniond rp = st.rot;
            Eigen::Vector3d pp = st.pos;
            const double perr = solve_lm(m, d, st.fingers, pre_target, rp, pp, qp, false, true,
                                         params_.max_iterations, 2 * tol, w, pen, depth_tol);
            const bool pre_ok = perr < 2 * tol &&
                                collision_free(d, obs, m.link_poses(root, qp), params_.penetration);
            if (!pre_ok) {
                // Stage D: grasp and pre-grasp together (one palm pose, both joint vectors).
                Eigen::Quaterniond rj = st.rot;
                Eigen::Vector3d pj = st.pos;
                Eigen::VectorXd qj = st.q;
                if (solve_joint(m, d, st.fingers, target, pre_target, rj, pj, qj, qp,
                                params_.max_iterations, tol, depth_tol, w, w2, pen)) {
                    const Eigen::Isometry3d rootj = root_pose(rj, pj);
                    const auto posesj = m.link_poses(rootj, qj);
                    double ej = 0;
                    for (int i = 0; i < 4; ++i)
                        ej = std::max(ej,
                                      (m.tip_centre(st.fingers[i], rootj, qj) - target[i]).norm());
                    if (ej < tol && collision_free(d, obs, posesj, params_.penetration) &&
                        collision_free(d, obs, m.link_poses(rootj, qp), params_.penetration)) {
                        record(HandPlacement::kFeasible, st.fingers, rj, pj, qj, ej, &qp);
                        best.clearance = clearance_of(d, obs, posesj);
                        return best;
                    }
                }
                record(HandPlacement::kPregrasp, st.fingers, st.rot, st.pos, st.q, err, nullptr);
                continue;
            }
            record(HandPlacement::kFeasible, st.fingers, st.rot, st.pos, st.q, err, &qp);
            best.clearance = clearance_of(d, obs, poses);
            return best;
        }
    }
    if (best.cause == HandPlacement::kReach) {
        // Tell joint limits from reach: unclamped solves from the two best assignments.
        for (int a = 0; a < std::min(na, 2); ++a) {
            Start st = make_start(fits[a], 0);
            const double err = solve_lm(m, d, st.fingers, target, st.rot, st.pos, st.q, true, false,
                                        params_.max_iterations, tol, w);
            if (err < tol) {
                record(HandPlacement::kJointLimits, st.fingers, st.rot, st.pos, st.q, err, nullptr);
                break;
            }
        }
    }
    return best;
}

HandCheck HandSolver::check() const {
    auto self = std::make_shared<const HandSolver>(*this);
    return [self](const std::array<Eigen::Vector3d, 4>& p,
                  const std::array<Eigen::Vector3d, 4>& n) { return self->solve(p, n); };
}

std::string recheck(const HandModel& model, const Obstacles& obstacles,
                    const std::array<Eigen::Vector3d, 4>& p,
                    const std::array<Eigen::Vector3d, 4>& n, const HandPlacement& placement,
                    const SolverParams& params) {
    std::ostringstream out;
    out.precision(3);
    out << std::fixed;
    if (!placement.feasible())
        return "the placement is not feasible (cause " + std::to_string(placement.cause) + ")";
    std::array<bool, 4> used{};
    for (int i = 0; i < 4; ++i) {
        const int f = placement.fingers[i];
        if (f < 0 || f > 3 || used[f]) return "fingers is not a permutation of 0..3";
        used[f] = true;
    }
    const int dof = model.dof();
    if (static_cast<int>(placement.joints.size()) != dof ||
        static_cast<int>(placement.pregrasp_joints.size()) != dof)
        return "joints and pregrasp_joints must have " + std::to_string(dof) + " values";
    const auto& pp = placement.palm_pose;
    Eigen::Quaterniond rq(pp[6], pp[3], pp[4], pp[5]);
    if (std::abs(rq.norm() - 1) > 1e-6) return "palm_pose's quaternion is not unit";
    const Eigen::Isometry3d root = root_pose(rq, Eigen::Vector3d(pp[0], pp[1], pp[2]));
    const auto data = build_data(model);
    const double r = model.tip_radius();

    auto check_config = [&](const std::vector<double>& qv, double back, double tol,
                            const char* what) -> std::string {
        const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(qv.data(), dof);
        for (int v = 0; v < dof; ++v)
            if (!(q[v] >= model.lower()[v] - kLimitSlack &&
                  q[v] <= model.upper()[v] + kLimitSlack)) {
                std::ostringstream o;
                o << what << "joint " << model.joint_names()[v] << " = " << q[v]
                  << " is outside its limits [" << model.lower()[v] << ", " << model.upper()[v]
                  << "]";
                return o.str();
            }
        for (int i = 0; i < 4; ++i) {
            const int f = placement.fingers[i];
            const Eigen::Vector3d nn = n[i].normalized();
            const Eigen::Vector3d t = p[i] - r * nn - back * nn;
            const double e = (model.tip_centre(f, root, q) - t).norm();
            if (!(e <= tol + 1e-12)) {
                std::ostringstream o;
                o.precision(1);
                o << std::fixed << what << "tip " << f << " (" << model.tips()[f] << ") is "
                  << e * 1e3 << " mm from its " << (back > 0 ? "pre-grasp target" : "contact");
                return o.str();
            }
        }
        int which = -1;
        double depth = 0;
        if (!collision_free(*data, obstacles, model.link_poses(root, q), params.penetration, &which,
                            &depth)) {
            std::ostringstream o;
            o.precision(1);
            o << std::fixed << what << "link " << model.links()[data->shapes[which].link].name
              << " collides: an obstacle " << depth * 1e3 << " mm deep in its "
              << (data->shapes[which].shape.kind == CollisionShape::kBox ? "box" : "sphere");
            return o.str();
        }
        return "";
    };
    std::string why = check_config(placement.joints, 0.0, params.tip_tolerance, "");
    if (!why.empty()) return why;
    return check_config(placement.pregrasp_joints, params.pregrasp_distance,
                        2 * params.tip_tolerance, "pre-grasp: ");
}

}  // namespace fcgrasp::hand
