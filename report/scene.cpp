#include "report/scene.hpp"

#include <algorithm>

#include "report/layout.hpp"

namespace fcgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// What the view must show: the points, the concurrency points near them (far ones would shrink
/// the object to a dot) and the cones of the two grasps drawn in (c) and (d).
std::vector<Eigen::Vector3d> points_to_fit(const std::vector<Eigen::Vector3d>& points,
                                           const std::vector<DocGrasp>& grasps,
                                           const Eigen::Vector3d& box_centre, double radius_m,
                                           double cone_height_m) {
    std::vector<Eigen::Vector3d> fit = points;
    for (const DocGrasp& g : grasps)
        if (g.concurrency && (*g.concurrency - box_centre).norm() <= 3.0 * radius_m)
            fit.push_back(*g.concurrency);
    for (std::size_t i = 0; i < std::min<std::size_t>(2, grasps.size()); ++i)
        for (int k = 0; k < 4; ++k)
            fit.push_back(grasps[i].positions[k] + cone_height_m * grasps[i].normals[k]);
    return fit;
}

}  // namespace

ReportScene make_scene(const std::vector<Eigen::Vector3d>& points,
                       const std::vector<Eigen::Vector3d>& normals,
                       const std::vector<DocGrasp>& grasps, double half_angle_deg,
                       const ReportOptions& options, const std::vector<std::uint8_t>& inferred) {
    Eigen::Vector3d lo = points.front(), hi = lo;
    for (const auto& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d box_centre = (lo + hi) / 2.0;
    const double radius_m = std::max(1e-9, (hi - lo).norm() / 2.0);
    const double cone_height_m = 0.3 * radius_m;
    const ViewFrame frame{kPanelWidth, kPanelHeight, kCaptionHeight, kPanelMargin,
                          options.supersample};
    const View view = fit_view(view_rotation(points, options.tilt_deg, options.turn_deg),
                               points_to_fit(points, grasps, box_centre, radius_m, cone_height_m),
                               box_centre, frame);

    ReportScene scene{view, Canvas({kPanelWidth, kPanelHeight}, options.supersample), cone_height_m,
                      half_angle_deg * kPi / 180.0};
    const double disc_radius_m = 0.9 * median_spacing(points);
    draw_surface(scene.surface, view, points, normals, disc_radius_m, inferred);
    for (std::size_t i = 0; i < std::min(inferred.size(), points.size()); ++i)
        scene.num_inferred += inferred[i] != 0;
    // Overlays on the discs must not be taken for hidden: the discs' own depth range, and two
    // render pixels of slack.
    scene.surface.depth_tolerance =
        std::max(1.5 * disc_radius_m, 2.0 * options.supersample / view.scale);
    return scene;
}

}  // namespace fcgrasp
