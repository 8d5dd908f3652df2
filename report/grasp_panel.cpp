// Panels (c) and (d): one grasp with its contacts, friction cones and lines of force.
#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "report/colours.hpp"
#include "report/layout.hpp"
#include "report/panels.hpp"
#include "report/text.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The friction cones: apex at the contact, axis along the inward normal, filled into `cones`
/// and outlined into `outlines`.
void draw_cones(const ReportScene& scene, const DocGrasp& g, Layer& cones, Layer& outlines) {
    const double base_r = scene.cone_height_m * std::tan(scene.half_angle_rad);
    for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d axis = g.normals[k];
        const Eigen::Vector3d e1 = axis.unitOrthogonal();
        const Eigen::Vector3d e2 = axis.cross(e1);
        std::vector<cv::Point> outline{to_pixel(scene.view.project(g.positions[k]))};
        for (int j = 0; j < 48; ++j) {
            const double a = 2.0 * kPi * j / 48;
            outline.push_back(
                to_pixel(scene.view.project(g.positions[k] + scene.cone_height_m * axis +
                                            base_r * (std::cos(a) * e1 + std::sin(a) * e2))));
        }
        std::vector<cv::Point> hull;
        cv::convexHull(outline, hull);
        const int s = scene.surface.s;
        cones.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
            cv::fillConvexPoly(m, hull, col, cv::LINE_8);
        });
        outlines.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
            cv::polylines(m, hull, true, col, s, cv::LINE_8);
        });
    }
}

/// The two strokes of an arrow head at `tip` for a shaft from `tail` (projected points), into
/// `layer`; none for shafts too short to show one.
void draw_arrow_head(const Eigen::Vector3d& tail, const Eigen::Vector3d& tip,
                     const cv::Scalar& colour, int s, Layer& layer) {
    const Eigen::Vector2d shaft = (tip - tail).head<2>();
    if (shaft.norm() < 4.0 * s) return;
    const Eigen::Vector2d back_dir = -shaft.normalized() * 14.0 * s;
    for (const double turn : {-0.45, 0.45}) {
        const Eigen::Vector2d w = Eigen::Rotation2Dd(turn) * back_dir;
        layer.draw(colour, [&](cv::Mat& m, const cv::Scalar& col) {
            cv::line(m, to_pixel(tip),
                     cv::Point(static_cast<int>(std::lround(tip.x() + w.x())),
                               static_cast<int>(std::lround(tip.y() + w.y()))),
                     col, 3 * s, cv::LINE_8);
        });
    }
}

/// The lines of action from each contact to the concurrency point, and the finger's force as an
/// arrow from the contact along that line into its friction cone (the point may lie on either
/// side of the contact).
void draw_forces(const Canvas& c, const ReportScene& scene, const DocGrasp& g, Layer& front,
                 Layer& back) {
    const View& view = scene.view;
    for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d to_point = *g.concurrency - g.positions[k];
        if (to_point.norm() < 1e-12) continue;
        draw_segment(c, view, g.positions[k], *g.concurrency, finger_bgr(k), c.s, front, back);
        const Eigen::Vector3d force = to_point.dot(g.normals[k]) >= 0.0
                                          ? to_point.normalized()
                                          : Eigen::Vector3d(-to_point.normalized());
        const Eigen::Vector3d tip = g.positions[k] + 0.9 * scene.cone_height_m * force;
        draw_segment(c, view, g.positions[k], tip, finger_bgr(k), 3 * c.s, front, back);
        const Eigen::Vector3d tip_px = view.project(tip);
        draw_arrow_head(view.project(g.positions[k]), tip_px, finger_bgr(k), c.s,
                        c.visible(tip_px) ? front : back);
    }
}

bool contact_observed(const DocGrasp& g, int k) { return !g.observed || (*g.observed)[k]; }

/// The contacts: discs in the finger colours, numbered 1..4 (the numbers go on as texts); an
/// inferred contact (on completed surface) is hollow: a thick ring in its finger colour around
/// white, its number in the finger colour.
void draw_contacts(Canvas& c, const View& view, const DocGrasp& g, Layer& front, Layer& back) {
    const int s = c.s;
    for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d p = view.project(g.positions[k]);
        Layer& layer = c.visible(p) ? front : back;
        const bool seen = contact_observed(g, k);
        layer.draw(seen ? finger_bgr(k) : cv::Scalar(255, 255, 255),
                   [&](cv::Mat& m, const cv::Scalar& col) {
                       cv::circle(m, to_pixel(p), 11 * s, col, cv::FILLED, cv::LINE_8);
                   });
        if (!seen)
            layer.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
                cv::circle(m, to_pixel(p), 9 * s, col, 4 * s, cv::LINE_8);
            });
        layer.draw(cv::Scalar(30, 30, 30), [&](cv::Mat& m, const cv::Scalar& col) {
            cv::circle(m, to_pixel(p), 11 * s, col, s, cv::LINE_8);
        });
        c.texts.push_back({std::to_string(k + 1),
                           {p.x(), p.y()},
                           seen ? cv::Scalar(255, 255, 255) : finger_bgr(k),
                           0.5,
                           2,
                           true});
    }
}

/// The key of the contact discs, at the panel's bottom right: filled observed, hollow inferred.
void draw_contact_legend(cv::Mat& panel) {
    const cv::Scalar ink(40, 40, 40), colour = finger_bgr(0);
    const int y = kPanelHeight - 40, x = kPanelWidth - 320;
    cv::circle(panel, {x, y}, 8, colour, cv::FILLED, cv::LINE_AA);
    cv::circle(panel, {x, y}, 8, ink, 1, cv::LINE_AA);
    cv::putText(panel, "observed contact", {x + 14, y + 5}, kReportFont, 0.45, ink, 1, cv::LINE_AA);
    cv::circle(panel, {x + 170, y}, 8, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
    cv::circle(panel, {x + 170, y}, 6, colour, 3, cv::LINE_AA);
    cv::circle(panel, {x + 170, y}, 8, ink, 1, cv::LINE_AA);
    cv::putText(panel, "inferred contact", {x + 184, y + 5}, kReportFont, 0.45, ink, 1,
                cv::LINE_AA);
}

/// A grasp without a concurrency point: each finger's force (the exact test's equilibrium) as an
/// arrow from its contact into its friction cone.
void draw_equilibrium_forces(const Canvas& c, const ReportScene& scene, const DocGrasp& g,
                             Layer& front, Layer& back) {
    const View& view = scene.view;
    for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d f = (*g.forces)[k];
        if (!(f.norm() > 0.0)) continue;
        const Eigen::Vector3d tip = g.positions[k] + 0.9 * scene.cone_height_m * f.normalized();
        draw_segment(c, view, g.positions[k], tip, finger_bgr(k), 3 * c.s, front, back);
        const Eigen::Vector3d tip_px = view.project(tip);
        draw_arrow_head(view.project(g.positions[k]), tip_px, finger_bgr(k), c.s,
                        c.visible(tip_px) ? front : back);
    }
}

/// The ring at the concurrency point, drawn over everything.
void draw_concurrency_ring(Canvas& c, const View& view, const Eigen::Vector3d& point) {
    const cv::Point at = to_pixel(view.project(point));
    cv::circle(c.colour, at, 7 * c.s, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::circle(c.colour, at, 6 * c.s, cv::Scalar(0, 0, 0), 3 * c.s);
}

void caption_grasp(cv::Mat& panel, const DocGrasp& g, int which, double half_angle_rad) {
    const std::string contacts = "contacts 1-4 = points " + std::to_string(g.indices[0]) + ", " +
                                 std::to_string(g.indices[1]) + ", " +
                                 std::to_string(g.indices[2]) + ", " +
                                 std::to_string(g.indices[3]) + "; friction cones of " +
                                 format_fixed(half_angle_rad * 180.0 / kPi, 1) + " deg";
    std::string forces =
        g.concurrency ? "arrows: finger forces in the cones; their lines meet at the ring"
        : g.forces    ? "arrows: the exact test's equilibrium; their lines do not meet"
                      : "no concurrency point in the document";
    const std::string epsilon = g.epsilon ? format_fixed(*g.epsilon, 3) : std::string("n/a");
    if (g.observed) {
        int inferred = 0;
        for (int k = 0; k < 4; ++k) inferred += contact_observed(g, k) ? 0 : 1;
        forces += "; " + std::to_string(inferred) + " of 4 contacts inferred";
    }
    draw_caption(
        panel,
        std::string(which == 0 ? "(c) best grasp" : "(d) second best grasp") + ", eps = " + epsilon,
        contacts, forces);
    cv::putText(panel, "paler: behind the surface", {20, kPanelHeight - 14}, kReportFont, 0.45,
                cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
}

}  // namespace

cv::Mat draw_grasp_panel(const ReportScene& scene, const std::vector<DocGrasp>& grasps, int which) {
    Canvas c = faded_copy(scene.surface, 0.6);
    if (static_cast<std::size_t>(which) >= grasps.size()) {
        cv::Mat panel = finish(c);
        draw_caption(panel, std::string(which == 0 ? "(c)" : "(d)") + " no second grasp",
                     "the document lists only one grasp");
        return panel;
    }
    const DocGrasp& g = grasps[which];
    Layer cones(c.colour), back(c.colour), front(c.colour);
    draw_cones(scene, g, cones, back);
    if (g.concurrency)
        draw_forces(c, scene, g, front, back);
    else if (g.forces)
        draw_equilibrium_forces(c, scene, g, front, back);
    draw_contacts(c, scene.view, g, front, back);
    // Cones faint, hidden elements paler, visible ones solid.
    cones.composite(c.colour, 0.22);
    back.composite(c.colour, 0.45);
    front.composite(c.colour, 1.0);
    if (g.concurrency) draw_concurrency_ring(c, scene.view, *g.concurrency);
    cv::Mat panel = finish(c);
    caption_grasp(panel, g, which, scene.half_angle_rad);
    if (g.observed || scene.num_inferred > 0) {
        draw_contact_legend(panel);
        if (scene.num_inferred > 0) draw_surface_legend(panel);
    }
    return panel;
}

}  // namespace fcgrasp
