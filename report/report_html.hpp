#pragma once
/// report.html (issue 28): one self-contained page to inspect a grasps document in 3D, offline.
/// The viewer (viewer/: three.js and the page's code, bundled at build time) and the page template
/// are read from the viewer folder; the run's data is spliced in as one JSON payload
/// (viewer/README.md, "fcgrasp.report/1").
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fcgrasp {

struct HtmlReportInput {
    std::string title;                         ///< the page's header, e.g. the input's name
    const nlohmann::json* document = nullptr;  ///< the grasps document (grasps.json)
    const std::vector<Eigen::Vector3d>* positions = nullptr;  ///< the searched points
    const std::vector<Eigen::Vector3d>* normals = nullptr;    ///< their inward normals
    std::vector<std::uint8_t> inferred;    ///< per point, 1 = inferred (completed); empty: all seen
    std::vector<Eigen::Vector3f> context;  ///< the dense scene cloud (thinned to kMaxContext)
    /// The payload's `hand` entry (hand::viewer_hand), or null.
    nlohmann::json hand;
};

/// The dense context is thinned to at most this many points (a deterministic stride).
inline constexpr std::size_t kMaxContext = 20000;

/// The folder holding fcgrasp_viewer.js and report_template.html: $FCGRASP_DATA_DIR/viewer, the
/// build tree's viewer folder, or the installed one, the first that has both; "" when none does.
std::string viewer_folder();

/// The page's payload (without splicing); for tests and scripts.
nlohmann::json report_payload(const HtmlReportInput& in);

/// Writes the page to `path` (atomically). Throws InputError("report.html", ...) when the viewer
/// is not found (a build without the viewer_bundle target, or an install without share/fcgrasp).
void write_report_html(const std::string& path, const HtmlReportInput& in);

}  // namespace fcgrasp
