#pragma once
/// The report picture of a grasp search, after Figs. 8 and 9 of Niparnan & Sudsang: four panels
/// of one fixed view of the object,
///   (a) top left:     the sampled points, drawn as small discs shaded by their normals;
///   (b) top right:    the concurrency points of all grasps of the document, coloured by epsilon
///                     (colour bar at the panel's right edge), over a faded copy of (a);
///   (c) bottom left:  the best grasp (grasps[0]); (d) bottom right: the second best (grasps[1]):
///                     the four contacts in the finger colours (numbered 1..4), their friction
///                     cones (the document's parameters.half_angle_deg) and the lines of force
///                     from each contact to the concurrency point (black ring).
/// Elements hidden behind the surface are drawn paler. The view looks along the smallest
/// principal axis of the points, tilted and turned by ReportOptions, orthographic,
/// scaled so the points and concurrency points fit; it is the same in all panels.
///
/// With no grasps (`grasps` empty) the bottom row is a banner (kReportBanner) holding the
/// document's `reason`, wrapped to fit, instead of (c) and (d).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace fcgrasp {

/// The picture's size, pixels (columns x rows): 2 x 2 panels of kPanelWidth x kPanelHeight.
constexpr int kReportWidth = 1600;
constexpr int kReportHeight = 1200;
constexpr int kPanelWidth = 800;
constexpr int kPanelHeight = 600;

/// Panel `index` (0 = (a), 1 = (b), 2 = (c), 3 = (d)) of the picture.
inline cv::Rect report_panel(int index) {
    return {(index % 2) * kPanelWidth, (index / 2) * kPanelHeight, kPanelWidth, kPanelHeight};
}

/// The banner of an empty result: the whole bottom row.
inline cv::Rect report_banner() { return {0, kPanelHeight, kReportWidth, kPanelHeight}; }

/// Background colour of the panels (BGR).
inline cv::Scalar report_background() { return {255, 255, 255}; }

/// The colour of finger `finger` (0..3) as RGB, used in the picture and in the grasps PLY:
/// red, blue, green, orange.
std::array<std::uint8_t, 3> finger_colour_rgb(int finger);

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

/// Checks that `doc` is a `fcgrasp.grasps/1` document: `grasps` an array; each grasp with 4
/// `indices` (integers >= 0), 4 finite `positions` and 4 finite non-zero `normals`, `epsilon` a
/// number or null, and `concurrency_point` absent, null or 3 finite numbers;
/// `parameters.half_angle_deg` in (0, 90) when there are grasps. Throws InputError(subject, ...).
void check_grasps_document(const nlohmann::json& doc, const std::string& subject);

/// Checks that the grasps of a checked document fit `positions`, the points they were planned on
/// (metres): every index below positions.size() and every contact within 1e-6 m of the point it
/// indexes. Throws InputError(subject, ...) naming the index or the point otherwise.
void check_grasps_points(const nlohmann::json& doc, const std::vector<Eigen::Vector3d>& positions,
                         const std::string& subject);

/// Draws the picture (kReportWidth x kReportHeight, 8-bit BGR). `normals` are unit and point into
/// the object (as in SurfacePoints), same size as `points`. Throws InputError("report", ...) if
/// `points` is empty or the sizes differ, and as check_grasps_document() and
/// check_grasps_points() with subject "report".
cv::Mat render_report(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      const ReportOptions& options = {});

/// Writes render_report() as a PNG to `path`, via `path` + ".tmp" and a rename, so no half-written
/// file is left. Throws like render_report() and InputError(path, ...) if it cannot be written.
void write_report_png(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const nlohmann::json& grasps_doc,
                      const ReportOptions& options = {});

/// Writes `bytes` to `path` via `path` + ".tmp" and a rename. Throws InputError(path, ...).
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace fcgrasp
