#pragma once
/// The report picture of a grasp search, after Figs. 8 and 9 of Niparnan & Sudsang: four panels
/// of one fixed view of the object,
///   (a) top left:     the sampled points, drawn as small discs shaded by their normals;
///   (b) top right:    the concurrency points of all grasps of the document, coloured by epsilon
///                     (OpenCV's viridis; colour bar at the panel's right edge), over a faded copy
///                     of (a);
///   (c) bottom left:  the best grasp (grasps[0]); (d) bottom right: the second best (grasps[1]):
///                     the four contacts in the finger colours (numbered 1..4), their friction
///                     cones (the document's parameters.half_angle_deg) and the lines of force
///                     from each contact to the concurrency point (black ring).
/// Elements hidden behind the surface are drawn paler. The view looks along the smallest
/// principal axis of the points, tilted and turned by ReportOptions, orthographic,
/// scaled so the points and concurrency points fit; it is the same in all panels (view.hpp).
///
/// With no grasps (`grasps` empty) the bottom row is a banner (report_banner()) holding the
/// document's `reason`, wrapped to fit, instead of (c) and (d).
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "report/colours.hpp"
#include "report/grasps_document.hpp"
#include "report/layout.hpp"

namespace fcgrasp {

/// Settings of the picture.
struct ReportOptions {
    /// Tilt of the camera away from the smallest principal axis towards the image's up axis
    /// (the middle principal axis), degrees, [-89, 89]; 0 looks straight along the axis.
    double tilt_deg = 35.0;
    /// Turn of the camera about the image's up axis after the tilt, degrees, [-180, 180].
    double turn_deg = 20.0;
    /// Rendering is done at this multiple of the final size and scaled down (antialiasing),
    /// [1, 4].
    int supersample = 2;
    /// Throws InputError("report", ...) for a value out of range.
    void validate() const;
};

/// Draws the picture (kReportWidth x kReportHeight, 8-bit BGR). `normals` are unit and point into
/// the object (as in SurfacePoints), same size as `points`. `inferred` marks, per point, the
/// inferred ones (nonzero where the `observed` field is 0; empty = all observed): they are drawn
/// in inferred_bgr() in every panel, and the contacts the document says are not observed are
/// drawn hollow, each with a legend. Throws InputError("report", ...) if `points` is empty or
/// the sizes differ (also of a non-empty `inferred`), and as check_grasps_document() and
/// check_grasps_points() with subject "report".
cv::Mat render_report(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      const ReportOptions& options = {},
                      const std::vector<std::uint8_t>& inferred = {});

/// Writes render_report() as a PNG to `path` with write_file_atomically(), so no half-written
/// file is left. Throws like render_report() and InputError(path, ...) if it cannot be written.
void write_report_png(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      const ReportOptions& options = {},
                      const std::vector<std::uint8_t>& inferred = {});

}  // namespace fcgrasp
