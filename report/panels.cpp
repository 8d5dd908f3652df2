#include "report/panels.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <set>
#include <utility>

#include "report/colours.hpp"
#include "report/layout.hpp"
#include "report/text.hpp"

namespace fcgrasp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The epsilons of the drawn grasps, for the colours and the colour bar.
struct EpsilonRange {
    double lo = kInf, hi = -kInf;
    bool empty() const { return !std::isfinite(lo); }
    /// Where `g` lies in the range, [0, 1]; 1 without epsilon or when all are equal.
    double fraction(const DocGrasp& g) const {
        return g.epsilon && hi > lo ? (*g.epsilon - lo) / (hi - lo) : 1.0;
    }
};

/// (depth, index) of the grasps with a concurrency point, farthest first: nearer ones are drawn
/// over them.
std::vector<std::pair<double, std::size_t>> far_to_near(const View& view,
                                                        const std::vector<DocGrasp>& grasps) {
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t i = 0; i < grasps.size(); ++i)
        if (grasps[i].concurrency) order.emplace_back(view.project(*grasps[i].concurrency).z(), i);
    std::sort(order.begin(), order.end(), std::greater<>());
    return order;
}

EpsilonRange epsilon_range(const std::vector<DocGrasp>& grasps,
                           const std::vector<std::pair<double, std::size_t>>& drawn) {
    EpsilonRange range;
    for (const auto& entry : drawn) {
        const DocGrasp& g = grasps[entry.second];
        if (!g.epsilon) continue;
        range.lo = std::min(range.lo, *g.epsilon);
        range.hi = std::max(range.hi, *g.epsilon);
    }
    return range;
}

std::size_t count_distinct(const std::vector<DocGrasp>& grasps,
                           const std::vector<std::pair<double, std::size_t>>& drawn) {
    std::set<std::array<double, 3>> distinct;
    for (const auto& entry : drawn) {
        const Eigen::Vector3d& q = *grasps[entry.second].concurrency;
        distinct.insert({q.x(), q.y(), q.z()});
    }
    return distinct.size();
}

/// The colour bar at the panel's right edge: epsilon from the lowest (bottom) to the highest.
void draw_epsilon_bar(cv::Mat& panel, const EpsilonRange& range) {
    const cv::Rect bar(kPanelWidth - 48, 120, 18, 220);
    for (int y = 0; y < bar.height; ++y)
        cv::line(panel, {bar.x, bar.y + y}, {bar.x + bar.width - 1, bar.y + y},
                 viridis_bgr(1.0 - static_cast<double>(y) / (bar.height - 1)), 1);
    cv::rectangle(panel, bar, cv::Scalar(60, 60, 60), 1);
    const cv::Scalar ink(40, 40, 40);
    cv::putText(panel, "eps", {bar.x - 6, bar.y - 24}, kReportFont, 0.5, ink, 1, cv::LINE_AA);
    cv::putText(panel, format_fixed(range.hi, 3), {bar.x - 16, bar.y - 6}, kReportFont, 0.45, ink,
                1, cv::LINE_AA);
    cv::putText(panel, format_fixed(range.lo, 3), {bar.x - 16, bar.y + bar.height + 18},
                kReportFont, 0.45, ink, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat draw_points_panel(const ReportScene& scene, std::size_t num_points) {
    cv::Mat panel = finish(scene.surface);
    if (scene.num_inferred == 0) {
        draw_caption(panel, "(a) " + std::to_string(num_points) + " sampled points",
                     "discs shaded by their normals; the same view in every panel");
        return panel;
    }
    draw_caption(panel,
                 "(a) " + std::to_string(num_points) + " sampled points, " +
                     std::to_string(scene.num_inferred) + " of them inferred",
                 "discs shaded by their normals; the same view in every panel");
    draw_surface_legend(panel);
    return panel;
}

void draw_surface_legend(cv::Mat& panel) {
    const cv::Scalar ink(40, 40, 40);
    const int y = kPanelHeight - 40;
    cv::circle(panel, {30, y}, 8, cv::Scalar(200, 196, 186), cv::FILLED, cv::LINE_AA);
    cv::circle(panel, {30, y}, 8, ink, 1, cv::LINE_AA);
    cv::putText(panel, "observed surface", {44, y + 5}, kReportFont, 0.45, ink, 1, cv::LINE_AA);
    cv::circle(panel, {200, y}, 8, inferred_bgr(), cv::FILLED, cv::LINE_AA);
    cv::circle(panel, {200, y}, 8, ink, 1, cv::LINE_AA);
    cv::putText(panel, "inferred surface (unseen)", {214, y + 5}, kReportFont, 0.45, ink, 1,
                cv::LINE_AA);
}

cv::Mat draw_concurrency_panel(const ReportScene& scene, const std::vector<DocGrasp>& grasps,
                               std::uint64_t num_grasps_found) {
    Canvas c = faded_copy(scene.surface, 0.35);
    const auto order = far_to_near(scene.view, grasps);
    const EpsilonRange range = epsilon_range(grasps, order);
    const int s = c.s;
    for (const auto& entry : order) {
        const DocGrasp& g = grasps[entry.second];
        const cv::Point at = to_pixel(scene.view.project(*g.concurrency));
        cv::circle(c.colour, at, 4 * s, viridis_bgr(range.fraction(g)), cv::FILLED, cv::LINE_8);
        cv::circle(c.colour, at, 4 * s, cv::Scalar(40, 40, 40), std::max(1, s / 2 + 1), cv::LINE_8);
    }
    cv::Mat panel = finish(c);
    std::string line2 = std::to_string(count_distinct(grasps, order)) + " distinct points";
    if (num_grasps_found > grasps.size())
        line2 += "; the document lists the best " + std::to_string(grasps.size()) + " of " +
                 std::to_string(num_grasps_found) + " grasps found";
    draw_caption(panel, "(b) concurrency points of " + std::to_string(order.size()) + " grasps",
                 "where the 4 lines of force of a grasp meet, coloured by its epsilon", line2);
    if (!range.empty()) draw_epsilon_bar(panel, range);
    return panel;
}

void draw_empty_banner(cv::Mat& area, const std::string& reason) {
    area.setTo(cv::Scalar(205, 232, 255));
    cv::rectangle(area, {0, 0, area.cols, area.rows}, cv::Scalar(40, 90, 200), 6);
    cv::putText(area, "No force-closure grasp found", {60, 110}, kReportFont, 1.6,
                cv::Scalar(20, 40, 170), 3, cv::LINE_AA);
    int y = 190;
    for (const std::string& line : wrap_lines(reason, 1.0, 2, area.cols - 120)) {
        if (y > area.rows - 30) break;
        cv::putText(area, line, {60, y}, kReportFont, 1.0, cv::Scalar(30, 30, 30), 2, cv::LINE_AA);
        y += 48;
    }
}

}  // namespace fcgrasp
