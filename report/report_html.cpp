#include "report/report_html.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grasp/error.hpp"
#include "io/atomic_file.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBundle = "fcgrasp_viewer.js";
constexpr const char* kTemplate = "report_template.html";
constexpr const char* kBundleMark = "/*FCGRASP_BUNDLE*/";
constexpr const char* kDataMark = "/*FCGRASP_DATA*/";

bool has_viewer(const fs::path& dir) {
    std::error_code ec;
    return fs::is_regular_file(dir / kBundle, ec) && fs::is_regular_file(dir / kTemplate, ec);
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) throw InputError("report.html", "cannot read " + p.string());
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

nlohmann::json flat(const std::vector<Eigen::Vector3d>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const Eigen::Vector3d& p : v) {
        // Single precision is enough for a picture and halves the page.
        a.push_back(static_cast<float>(p.x()));
        a.push_back(static_cast<float>(p.y()));
        a.push_back(static_cast<float>(p.z()));
    }
    return a;
}

/// The payload inside <script type="application/json">: no "</" (it would close the element) and
/// no "<!--" (it would open an escaped state); both only occur inside JSON strings, where the
/// escapes mean the same.
std::string script_safe(const std::string& json) {
    std::string out;
    out.reserve(json.size() + 16);
    for (std::size_t i = 0; i < json.size(); ++i) {
        if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') {
            out += "<\\/";
            ++i;
        } else if (json.compare(i, 4, "<!--") == 0) {
            out += "\\u003c!--";
            i += 3;
        } else {
            out += json[i];
        }
    }
    return out;
}

}  // namespace

std::string viewer_folder() {
    std::vector<fs::path> candidates;
    if (const char* env = std::getenv("FCGRASP_DATA_DIR"))
        candidates.push_back(fs::path(env) / "viewer");
    candidates.push_back(FCGRASP_VIEWER_BUILD_DIR);
    candidates.push_back(FCGRASP_VIEWER_INSTALL_DIR);
    for (const fs::path& c : candidates)
        if (has_viewer(c)) return c.string();
    return "";
}

nlohmann::json report_payload(const HtmlReportInput& in) {
    using nlohmann::json;
    const json& doc = *in.document;
    json payload = {{"format", "fcgrasp.report/1"}, {"title", in.title}, {"document", doc}};
    json points = {{"positions", in.positions ? flat(*in.positions) : json::array()},
                   {"normals", in.normals ? flat(*in.normals) : json::array()}};
    if (!in.inferred.empty()) {
        json observed = json::array();
        for (const std::uint8_t f : in.inferred) observed.push_back(f ? 0 : 1);
        points["observed"] = std::move(observed);
    }
    payload["points"] = std::move(points);
    if (!in.context.empty()) {
        const std::size_t stride = (in.context.size() + kMaxContext - 1) / kMaxContext;
        json c = json::array();
        for (std::size_t i = 0; i < in.context.size(); i += stride)
            for (int k = 0; k < 3; ++k) c.push_back(in.context[i][k]);
        payload["context"] = {{"positions", std::move(c)}};
    } else {
        payload["context"] = nullptr;
    }
    payload["support_plane"] = doc.contains("support_plane") ? doc["support_plane"] : json();
    // The objects of a segmented frame: their boxes, from the centroid and the extent.
    json objects = json::array();
    if (doc.contains("objects") && doc["objects"].is_array())
        for (const json& o : doc["objects"]) {
            if (!o.contains("centroid") || !o.contains("extent")) continue;
            json lo = json::array(), hi = json::array();
            for (std::size_t k = 0; k < 3; ++k) {
                const double c = o["centroid"][k].get<double>(), e = o["extent"][k].get<double>();
                lo.push_back(c - 0.5 * e);
                hi.push_back(c + 0.5 * e);
            }
            objects.push_back({{"id", o.value("id", 0)},
                               {"centroid", o["centroid"]},
                               {"bbox_min", lo},
                               {"bbox_max", hi}});
        }
    payload["objects"] = objects.empty() ? json() : objects;
    payload["hand"] = in.hand;
    return payload;
}

void write_report_html(const std::string& path, const HtmlReportInput& in) {
    const std::string dir = viewer_folder();
    if (dir.empty())
        throw InputError("report.html",
                         "the viewer is not built (no fcgrasp_viewer.js in the build's viewer/ "
                         "nor in share/fcgrasp/viewer): build the viewer_bundle target");
    const std::string page = read_text(fs::path(dir) / kTemplate);
    const std::string bundle = read_text(fs::path(dir) / kBundle);
    // Both marks are found in the template first, then spliced: neither inserted text is searched.
    const std::size_t b = page.find(kBundleMark), d = page.find(kDataMark);
    if (b == std::string::npos || d == std::string::npos)
        throw InputError("report.html", fs::path(dir).append(kTemplate).string() +
                                            " lacks its placeholders; rebuild viewer_bundle");
    const std::string data = script_safe(report_payload(in).dump());
    std::string out;
    out.reserve(page.size() + bundle.size() + data.size());
    const bool bundle_first = b < d;
    const std::size_t first = bundle_first ? b : d, second = bundle_first ? d : b;
    const std::string& first_text = bundle_first ? bundle : data;
    const std::string& second_text = bundle_first ? data : bundle;
    const std::size_t first_len = std::string(bundle_first ? kBundleMark : kDataMark).size();
    const std::size_t second_len = std::string(bundle_first ? kDataMark : kBundleMark).size();
    out.append(page, 0, first);
    out += first_text;
    out.append(page, first + first_len, second - first - first_len);
    out += second_text;
    out.append(page, second + second_len, std::string::npos);
    write_file_atomically(path, out);
}

}  // namespace fcgrasp
