#include "report/report.hpp"

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "grasp/error.hpp"
#include "io/atomic_file.hpp"
#include "report/panels.hpp"
#include "report/scene.hpp"
#include "report/text.hpp"

namespace fcgrasp {
namespace {

using nlohmann::json;

std::string number(double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%g", value);
    return buffer;
}

void check_points(const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals) {
    if (points.empty()) throw InputError("report", "no points to draw");
    if (normals.size() != points.size())
        throw InputError("report", std::to_string(points.size()) + " points but " +
                                       std::to_string(normals.size()) + " normals");
    for (std::size_t i = 0; i < points.size(); ++i)
        if (!points[i].allFinite() || !normals[i].allFinite() || normals[i].norm() < 1e-9)
            throw InputError("report", "point " + std::to_string(i) +
                                           " has a non-finite coordinate or a zero normal");
}

/// parameters.half_angle_deg of a checked document; 0 when it has no grasps (then it may lack
/// one).
double half_angle_deg(const json& doc) {
    return doc["grasps"].empty() ? 0.0 : doc["parameters"]["half_angle_deg"].get<double>();
}

/// stats.num_grasps, or 0 when the document does not say.
std::uint64_t num_grasps_found(const json& doc) {
    if (doc.contains("stats") && doc["stats"].is_object() && doc["stats"].contains("num_grasps") &&
        doc["stats"]["num_grasps"].is_number_unsigned())
        return doc["stats"]["num_grasps"].get<std::uint64_t>();
    return 0;
}

std::string empty_reason(const json& doc) {
    if (doc.contains("reason") && doc["reason"].is_string())
        return doc["reason"].get<std::string>();
    return "the grasps document lists no grasps and gives no reason";
}

/// The run id ties the picture to the rest of the output set: at the bottom right of (a).
void draw_run_id(cv::Mat& report, const json& doc) {
    if (!doc.contains("run_id") || !doc["run_id"].is_string()) return;
    cv::putText(report, "run " + doc["run_id"].get<std::string>(),
                {kPanelWidth - 290, kPanelHeight - 14}, kReportFont, 0.4, cv::Scalar(140, 140, 140),
                1, cv::LINE_AA);
}

void draw_borders(cv::Mat& report, bool banner) {
    const cv::Scalar grey(180, 180, 180);
    cv::line(report, {kPanelWidth, 0}, {kPanelWidth, banner ? kPanelHeight : kReportHeight}, grey,
             2);
    if (!banner) cv::line(report, {0, kPanelHeight}, {kReportWidth, kPanelHeight}, grey, 2);
}

}  // namespace

void ReportOptions::validate() const {
    if (!std::isfinite(tilt_deg) || tilt_deg < -89.0 || tilt_deg > 89.0)
        throw InputError("report", "tilt_deg = " + number(tilt_deg) + " must be in [-89, 89]");
    if (!std::isfinite(turn_deg) || turn_deg < -180.0 || turn_deg > 180.0)
        throw InputError("report", "turn_deg = " + number(turn_deg) + " must be in [-180, 180]");
    if (supersample < 1 || supersample > 4)
        throw InputError("report",
                         "supersample = " + std::to_string(supersample) + " must be in [1, 4]");
}

cv::Mat render_report(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const json& grasps_doc,
                      const ReportOptions& options, const std::vector<std::uint8_t>& inferred) {
    options.validate();
    check_points(points, normals);
    if (!inferred.empty() && inferred.size() != points.size())
        throw InputError("report", std::to_string(points.size()) + " points but " +
                                       std::to_string(inferred.size()) + " observed flags");
    check_grasps_document(grasps_doc, "report");
    check_grasps_points(grasps_doc, points, "report");
    const std::vector<DocGrasp> grasps = read_grasps(grasps_doc);
    const ReportScene scene =
        make_scene(points, normals, grasps, half_angle_deg(grasps_doc), options, inferred);

    cv::Mat report(kReportHeight, kReportWidth, CV_8UC3, report_background());
    draw_points_panel(scene, points.size()).copyTo(report(report_panel(0)));
    draw_concurrency_panel(scene, grasps, num_grasps_found(grasps_doc))
        .copyTo(report(report_panel(1)));
    if (grasps.empty()) {
        cv::Mat banner = report(report_banner());
        draw_empty_banner(banner, empty_reason(grasps_doc));
    } else {
        for (int which = 0; which < 2; ++which)
            draw_grasp_panel(scene, grasps, which).copyTo(report(report_panel(2 + which)));
    }
    draw_run_id(report, grasps_doc);
    draw_borders(report, grasps.empty());
    return report;
}

void write_report_png(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const json& grasps_doc,
                      const ReportOptions& options, const std::vector<std::uint8_t>& inferred) {
    const cv::Mat image = render_report(points, normals, grasps_doc, options, inferred);
    std::vector<unsigned char> png;
    bool ok = false;
    try {
        ok = cv::imencode(".png", image, png, {cv::IMWRITE_PNG_COMPRESSION, 6});
    } catch (const cv::Exception& e) {
        throw InputError(path, std::string("OpenCV could not encode the PNG: ") + e.what());
    }
    if (!ok) throw InputError(path, "OpenCV could not encode the PNG");
    write_file_atomically(path, std::string(png.begin(), png.end()));
}

}  // namespace fcgrasp
