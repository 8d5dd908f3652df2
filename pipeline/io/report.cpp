#include "pipeline/io/report.hpp"

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string number(double value) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%g", value);
    return buffer;
}

std::string fixed(double value, int decimals) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
    return buffer;
}

cv::Scalar bgr(const std::array<std::uint8_t, 3>& rgb) {
    return {rgb[2] * 1.0, rgb[1] * 1.0, rgb[0] * 1.0};
}

cv::Scalar finger_bgr(int finger) { return bgr(finger_colour_rgb(finger)); }

/// Hershey fonts draw ASCII only.
std::string ascii(const std::string& text) {
    std::string out;
    for (const char c : text) out += (static_cast<unsigned char>(c) < 128) ? c : '?';
    return out;
}

bool finite_vector(const json& v) {
    if (!v.is_array() || v.size() != 3) return false;
    for (const json& x : v)
        if (!x.is_number() || !std::isfinite(x.get<double>())) return false;
    return true;
}

Eigen::Vector3d to_vector(const json& v) {
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

std::string format_vector(const Eigen::Vector3d& v) {
    return "(" + fixed(v.x(), 6) + ", " + fixed(v.y(), 6) + ", " + fixed(v.z(), 6) + ")";
}

/// A grasp of the document, read after check_grasps_document().
struct DocGrasp {
    std::array<Eigen::Vector3d, 4> positions;
    std::array<Eigen::Vector3d, 4> normals;  ///< inward, unit
    std::array<std::uint64_t, 4> indices;
    std::optional<Eigen::Vector3d> concurrency;
    std::optional<double> epsilon;
};

std::vector<DocGrasp> read_grasps(const json& doc) {
    std::vector<DocGrasp> out;
    for (const json& g : doc["grasps"]) {
        DocGrasp d;
        for (int k = 0; k < 4; ++k) {
            d.positions[k] = to_vector(g["positions"][k]);
            d.normals[k] = to_vector(g["normals"][k]).normalized();
            d.indices[k] = g["indices"][k].get<std::uint64_t>();
        }
        if (g.contains("concurrency_point") && !g["concurrency_point"].is_null())
            d.concurrency = to_vector(g["concurrency_point"]);
        if (g["epsilon"].is_number()) d.epsilon = g["epsilon"].get<double>();
        out.push_back(d);
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// The view: orthographic, looking along the smallest principal axis, tilted.

struct View {
    Eigen::Matrix3d R_view_world;  ///< rows: image right, image up, towards the camera
    Eigen::Vector3d centre_world;  ///< appears at (cx, cy)
    double scale = 1.0;            ///< render pixels per metre
    double cx = 0.0, cy = 0.0;     ///< render pixels
    /// (u, v) render pixels and depth (metres, larger = farther).
    Eigen::Vector3d project(const Eigen::Vector3d& p) const {
        const Eigen::Vector3d q = R_view_world * (p - centre_world);
        return {cx + scale * q.x(), cy - scale * q.y(), -q.z()};
    }
};

/// Sign-fixes `v` so that its largest component is positive (a reproducible eigenvector).
Eigen::Vector3d canonical(Eigen::Vector3d v) {
    Eigen::Index i = 0;
    v.cwiseAbs().maxCoeff(&i);
    return v(i) < 0 ? Eigen::Vector3d(-v) : v;
}

Eigen::Matrix3d view_rotation(const std::vector<Eigen::Vector3d>& points,
                              const ReportOptions& options) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) mean += p;
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    // Eigenvalues ascending: the largest axis across the (landscape) panel, the middle one up.
    const Eigen::Vector3d right = canonical(eig.eigenvectors().col(2));
    const Eigen::Vector3d up = canonical(eig.eigenvectors().col(1));
    const Eigen::Vector3d toward = right.cross(up).normalized();
    const double el = options.tilt_deg * kPi / 180.0;
    const double az = options.turn_deg * kPi / 180.0;
    // Tilt the camera towards `up`, then turn it about the new up.
    const Eigen::Vector3d toward1 = std::cos(el) * toward + std::sin(el) * up;
    const Eigen::Vector3d up1 = std::cos(el) * up - std::sin(el) * toward;
    const Eigen::Vector3d toward2 = std::cos(az) * toward1 + std::sin(az) * right;
    const Eigen::Vector3d right2 = std::cos(az) * right - std::sin(az) * toward1;
    Eigen::Matrix3d R;
    R.row(0) = right2.transpose();
    R.row(1) = up1.transpose();
    R.row(2) = toward2.transpose();
    return R;
}

/// Median distance from a point to its nearest neighbour, over up to 400 of the points.
double median_spacing(const std::vector<Eigen::Vector3d>& points) {
    const std::size_t n = points.size();
    const std::size_t stride = std::max<std::size_t>(1, n / 400);
    std::vector<double> d;
    for (std::size_t i = 0; i < n; i += stride) {
        double best = kInf;
        for (std::size_t j = 0; j < n; ++j)
            if (j != i) best = std::min(best, (points[j] - points[i]).squaredNorm());
        if (std::isfinite(best) && best > 0.0) d.push_back(std::sqrt(best));
    }
    if (d.empty()) return 0.0;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
}

// ---------------------------------------------------------------------------------------------
// Drawing.

/// One panel at render resolution: the surface's colour and depth, and overlay layers.
struct Canvas {
    int s = 1;  ///< supersampling factor
    cv::Mat colour;
    cv::Mat depth;  ///< CV_64F, metres, +inf where no surface
    double depth_tolerance = 0.0;

    struct Text {
        std::string text;
        cv::Point2d at_render;
        cv::Scalar colour;
        double font_scale;
        int thickness;
        bool centred;
    };
    std::vector<Text> texts;  ///< drawn after scaling down, at final resolution

    bool visible(const Eigen::Vector3d& uvd) const {
        const int u = static_cast<int>(std::floor(uvd.x()));
        const int v = static_cast<int>(std::floor(uvd.y()));
        if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return true;
        return uvd.z() <= depth.at<double>(v, u) + depth_tolerance;
    }
};

/// A layer drawn over the canvas with an opacity: colour and coverage are drawn together.
struct Layer {
    cv::Mat colour, alpha;
    explicit Layer(const cv::Mat& like)
        : colour(like.size(), CV_8UC3, cv::Scalar::all(0)),
          alpha(like.size(), CV_8U, cv::Scalar(0)) {}
    template <class Draw>
    void draw(const cv::Scalar& c, Draw&& f) {
        f(colour, c);
        f(alpha, cv::Scalar(255));
    }
    void composite(cv::Mat& target, double opacity) const {
        for (int v = 0; v < target.rows; ++v) {
            auto* t = target.ptr<cv::Vec3b>(v);
            const auto* c = colour.ptr<cv::Vec3b>(v);
            const auto* a = alpha.ptr<std::uint8_t>(v);
            for (int u = 0; u < target.cols; ++u) {
                if (a[u] == 0) continue;
                const double w = opacity * a[u] / 255.0;
                for (int k = 0; k < 3; ++k)
                    t[u][k] = cv::saturate_cast<std::uint8_t>((1.0 - w) * t[u][k] + w * c[u][k]);
            }
        }
    }
};

cv::Point px(const Eigen::Vector3d& uvd) {
    return {static_cast<int>(std::lround(uvd.x())), static_cast<int>(std::lround(uvd.y()))};
}

/// The points as discs of radius `radius_m` perpendicular to their normals, z-buffered, shaded by
/// the normal (two-sided Lambert) with a darker rim so the single points stay visible.
void draw_surface(Canvas& canvas, const View& view, const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, double radius_m) {
    const Eigen::Vector3d light = Eigen::Vector3d(-0.3, 0.4, 1.0).normalized();
    const double r_px = std::max(1.5 * canvas.s, radius_m * view.scale);
    const double r_m = r_px / view.scale;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d c = view.project(points[i]);
        Eigen::Vector3d n = view.R_view_world * (-normals[i]);  // outward, view frame
        if (n.z() < 0.0) n = -n;
        const double nz = std::max(n.z(), 0.25);
        const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(light));
        const int u0 = std::max(0, static_cast<int>(std::floor(c.x() - r_px)));
        const int u1 = std::min(canvas.colour.cols - 1, static_cast<int>(std::ceil(c.x() + r_px)));
        const int v0 = std::max(0, static_cast<int>(std::floor(c.y() - r_px)));
        const int v1 = std::min(canvas.colour.rows - 1, static_cast<int>(std::ceil(c.y() + r_px)));
        for (int v = v0; v <= v1; ++v) {
            for (int u = u0; u <= u1; ++u) {
                // The disc's point under the pixel: in-plane offsets (metres) and its height.
                const double dx = (u + 0.5 - c.x()) / view.scale;
                const double dy = -(v + 0.5 - c.y()) / view.scale;
                const double dz = -(n.x() * dx + n.y() * dy) / nz;
                const double rr = (dx * dx + dy * dy + dz * dz) / (r_m * r_m);
                if (rr > 1.0) continue;
                const double d = c.z() - dz;
                double& zb = canvas.depth.at<double>(v, u);
                if (d >= zb) continue;
                zb = d;
                const double rim = rr > 0.7 ? 0.82 : 1.0;
                const double g = 215.0 * shade * rim;
                canvas.colour.at<cv::Vec3b>(v, u) = cv::Vec3b(
                    cv::saturate_cast<std::uint8_t>(g * 1.02), cv::saturate_cast<std::uint8_t>(g),
                    cv::saturate_cast<std::uint8_t>(g * 0.95));
            }
        }
    }
}

/// Blends the canvas towards the background: the surface as a faded backdrop.
void fade(Canvas& canvas, double keep) {
    cv::Mat white(canvas.colour.size(), CV_8UC3, report_background());
    cv::addWeighted(canvas.colour, keep, white, 1.0 - keep, 0.0, canvas.colour);
}

/// A 3-D segment split into the runs in front of and behind the surface.
void draw_segment(const Canvas& canvas, const View& view, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b, const cv::Scalar& colour, int thickness, Layer& front,
                  Layer& back) {
    const Eigen::Vector3d pa = view.project(a), pb = view.project(b);
    const int steps = std::max(1, static_cast<int>(std::ceil((pb - pa).head<2>().norm())));
    int run_start = 0;
    bool run_visible = canvas.visible(pa);
    auto flush = [&](int end) {
        const Eigen::Vector3d p0 = pa + (pb - pa) * (static_cast<double>(run_start) / steps);
        const Eigen::Vector3d p1 = pa + (pb - pa) * (static_cast<double>(end) / steps);
        Layer& layer = run_visible ? front : back;
        layer.draw(colour, [&](cv::Mat& m, const cv::Scalar& c) {
            cv::line(m, px(p0), px(p1), c, thickness, cv::LINE_8);
        });
    };
    for (int i = 1; i <= steps; ++i) {
        const bool vis = canvas.visible(pa + (pb - pa) * (static_cast<double>(i) / steps));
        if (vis != run_visible) {
            flush(i);
            run_start = i;
            run_visible = vis;
        }
    }
    flush(steps);
}

/// Viridis, t in [0, 1].
cv::Scalar viridis(double t) {
    static const double stops[5][3] = {
        {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
    t = std::clamp(t, 0.0, 1.0) * 4.0;
    const int i = std::min(3, static_cast<int>(t));
    const double f = t - i;
    double rgb[3];
    for (int k = 0; k < 3; ++k) rgb[k] = stops[i][k] * (1.0 - f) + stops[i + 1][k] * f;
    return {rgb[2], rgb[1], rgb[0]};
}

/// Scales the canvas down to the panel and draws its texts at final resolution.
cv::Mat finish(const Canvas& canvas) {
    cv::Mat out;
    cv::resize(canvas.colour, out, cv::Size(kPanelWidth, kPanelHeight), 0, 0, cv::INTER_AREA);
    for (const Canvas::Text& t : canvas.texts) {
        cv::Point at(static_cast<int>(std::lround(t.at_render.x / canvas.s)),
                     static_cast<int>(std::lround(t.at_render.y / canvas.s)));
        if (t.centred) {
            int baseline = 0;
            const cv::Size size =
                cv::getTextSize(t.text, kFont, t.font_scale, t.thickness, &baseline);
            at.x -= size.width / 2;
            at.y += size.height / 2;
        }
        cv::putText(out, t.text, at, kFont, t.font_scale, t.colour, t.thickness, cv::LINE_AA);
    }
    return out;
}

/// The panel's title and up to two lines of explanation below it.
void caption(cv::Mat& panel, const std::string& title, const std::string& line1,
             const std::string& line2 = "") {
    cv::putText(panel, ascii(title), {18, 38}, kFont, 0.9, cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
    int y = 64;
    for (const std::string& line : {line1, line2}) {
        if (line.empty()) continue;
        cv::putText(panel, ascii(line), {20, y}, kFont, 0.5, cv::Scalar(90, 90, 90), 1,
                    cv::LINE_AA);
        y += 22;
    }
}

/// Lines of `text` no wider than `width` pixels.
std::vector<std::string> wrap(const std::string& text, double font_scale, int thickness,
                              int width) {
    std::vector<std::string> lines;
    std::string line, word;
    std::istringstream words(ascii(text));
    while (words >> word) {
        const std::string candidate = line.empty() ? word : line + " " + word;
        int baseline = 0;
        if (!line.empty() &&
            cv::getTextSize(candidate, kFont, font_scale, thickness, &baseline).width > width) {
            lines.push_back(line);
            line = word;
        } else {
            line = candidate;
        }
    }
    if (!line.empty()) lines.push_back(line);
    return lines;
}

std::string epsilon_text(const DocGrasp& g) {
    return g.epsilon ? fixed(*g.epsilon, 3) : std::string("n/a");
}

}  // namespace

std::array<std::uint8_t, 3> finger_colour_rgb(int finger) {
    static const std::array<std::uint8_t, 3> colours[4] = {
        {{220, 30, 40}}, {{30, 90, 220}}, {{20, 160, 60}}, {{245, 140, 0}}};
    if (finger < 0 || finger > 3)
        throw InputError("report", "finger = " + std::to_string(finger) + " must be in [0, 3]");
    return colours[finger];
}

void ReportOptions::validate() const {
    if (!std::isfinite(tilt_deg) || tilt_deg < -89.0 || tilt_deg > 89.0)
        throw InputError("report", "tilt_deg = " + number(tilt_deg) + " must be in [-89, 89]");
    if (!std::isfinite(turn_deg) || turn_deg < -180.0 || turn_deg > 180.0)
        throw InputError("report", "turn_deg = " + number(turn_deg) + " must be in [-180, 180]");
    if (supersample < 1 || supersample > 4)
        throw InputError("report",
                         "supersample = " + std::to_string(supersample) + " must be in [1, 4]");
}

void check_grasps_document(const json& doc, const std::string& doc_subject) {
    if (!doc.is_object() || !doc.contains("format") || doc["format"] != "fcgrasp.grasps/1")
        throw InputError(doc_subject,
                         "not a fcgrasp.grasps/1 document (no \"format\": "
                         "\"fcgrasp.grasps/1\")");
    if (!doc.contains("grasps") || !doc["grasps"].is_array())
        throw InputError(doc_subject, "\"grasps\" must be an array");
    const json& grasps = doc["grasps"];
    if (!grasps.empty()) {
        const json* half = nullptr;
        if (doc.contains("parameters") && doc["parameters"].is_object() &&
            doc["parameters"].contains("half_angle_deg"))
            half = &doc["parameters"]["half_angle_deg"];
        if (!half || !half->is_number() || !(half->get<double>() > 0.0) ||
            !(half->get<double>() < 90.0))
            throw InputError(doc_subject, "parameters.half_angle_deg must be a number in (0, 90)");
    }
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const json& g = grasps[i];
        const std::string which = "grasp " + std::to_string(i);
        if (!g.is_object()) throw InputError(doc_subject, which + " is not an object");
        for (const char* key : {"indices", "positions", "normals"})
            if (!g.contains(key) || !g[key].is_array() || g[key].size() != 4)
                throw InputError(doc_subject, which + ": \"" + key + "\" must hold 4 entries");
        for (int k = 0; k < 4; ++k) {
            if (!g["indices"][k].is_number_integer() || g["indices"][k].get<std::int64_t>() < 0)
                throw InputError(doc_subject, which + ": indices must be integers >= 0");
            if (!finite_vector(g["positions"][k]) || !finite_vector(g["normals"][k]))
                throw InputError(doc_subject,
                                 which + ": positions and normals must be 3 finite numbers each");
            if (to_vector(g["normals"][k]).norm() < 1e-9)
                throw InputError(doc_subject, which + ": normal " + std::to_string(k) + " is zero");
        }
        if (!g.contains("epsilon") || !(g["epsilon"].is_number() || g["epsilon"].is_null()))
            throw InputError(doc_subject, which + ": \"epsilon\" must be a number or null");
        if (g.contains("concurrency_point") && !g["concurrency_point"].is_null() &&
            !finite_vector(g["concurrency_point"]))
            throw InputError(doc_subject,
                             which + ": \"concurrency_point\" must be null or 3 finite numbers");
    }
}

void check_grasps_points(const json& doc, const std::vector<Eigen::Vector3d>& positions,
                         const std::string& points_subject) {
    const json& grasps = doc["grasps"];
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const json& g = grasps[i];
        const std::string which = "grasp " + std::to_string(i);
        for (int k = 0; k < 4; ++k) {
            const std::uint64_t index = g["indices"][k].get<std::uint64_t>();
            if (index >= positions.size())
                throw InputError(points_subject, "has " + std::to_string(positions.size()) +
                                                     " points but " + which +
                                                     " of the grasps document uses point " +
                                                     std::to_string(index) +
                                                     "; use the points the grasps were planned on");
            const Eigen::Vector3d p = to_vector(g["positions"][k]);
            if ((positions[index] - p).norm() > 1e-6)
                throw InputError(points_subject, "point " + std::to_string(index) + " is at " +
                                                     format_vector(positions[index]) +
                                                     " but contact " + std::to_string(k) + " of " +
                                                     which + " of the grasps document is at " +
                                                     format_vector(p) +
                                                     "; use the points the grasps were planned on");
        }
    }
}

cv::Mat render_report(const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const json& grasps_doc,
                      const ReportOptions& options) {
    options.validate();
    if (points.empty()) throw InputError("report", "no points to draw");
    if (normals.size() != points.size())
        throw InputError("report", std::to_string(points.size()) + " points but " +
                                       std::to_string(normals.size()) + " normals");
    for (std::size_t i = 0; i < points.size(); ++i)
        if (!points[i].allFinite() || !normals[i].allFinite() || normals[i].norm() < 1e-9)
            throw InputError("report", "point " + std::to_string(i) +
                                           " has a non-finite coordinate or a zero normal");
    check_grasps_document(grasps_doc, "report");
    check_grasps_points(grasps_doc, points, "report");
    const std::vector<DocGrasp> grasps = read_grasps(grasps_doc);
    const double half_angle_rad =
        grasps.empty() ? 0.0
                       : grasps_doc["parameters"]["half_angle_deg"].get<double>() * kPi / 180.0;

    // --- The view, fitted to the points, the concurrency points near them and the cones.
    const int s = options.supersample;
    View view;
    view.R_view_world = view_rotation(points, options);
    Eigen::Vector3d lo = points.front(), hi = lo;
    for (const auto& p : points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d box_centre = (lo + hi) / 2.0;
    const double radius_m = std::max(1e-9, (hi - lo).norm() / 2.0);
    const double cone_height_m = 0.3 * radius_m;
    std::vector<Eigen::Vector3d> fit = points;
    for (const DocGrasp& g : grasps)
        if (g.concurrency && (*g.concurrency - box_centre).norm() <= 3.0 * radius_m)
            fit.push_back(*g.concurrency);
    for (std::size_t i = 0; i < std::min<std::size_t>(2, grasps.size()); ++i)
        for (int k = 0; k < 4; ++k)
            fit.push_back(grasps[i].positions[k] + cone_height_m * grasps[i].normals[k]);
    Eigen::Vector2d vlo(kInf, kInf), vhi(-kInf, -kInf);
    for (const auto& p : fit) {
        const Eigen::Vector2d q = (view.R_view_world * p).head<2>();
        vlo = vlo.cwiseMin(q);
        vhi = vhi.cwiseMax(q);
    }
    const Eigen::Vector2d extent = (vhi - vlo).cwiseMax(1e-9);
    // Room for the two caption lines at the top and a margin elsewhere (final pixels).
    const double top = 100.0, margin = 30.0;
    view.scale = s * std::min((kPanelWidth - 2.0 * margin) / extent.x(),
                              (kPanelHeight - top - margin) / extent.y());
    const Eigen::Vector2d mid = (vlo + vhi) / 2.0;
    view.centre_world = view.R_view_world.transpose() *
                        Eigen::Vector3d(mid.x(), mid.y(), (view.R_view_world * box_centre).z());
    view.cx = s * kPanelWidth / 2.0;
    view.cy = s * (top + (kPanelHeight - top - margin) / 2.0);

    Canvas surface;
    surface.s = s;
    surface.colour = cv::Mat(s * kPanelHeight, s * kPanelWidth, CV_8UC3, report_background());
    surface.depth = cv::Mat(surface.colour.size(), CV_64F, cv::Scalar(kInf));
    const double disc_radius_m = 0.9 * median_spacing(points);
    draw_surface(surface, view, points, normals, disc_radius_m);
    surface.depth_tolerance = std::max(1.5 * disc_radius_m, 2.0 * s / view.scale);

    cv::Mat report(kReportHeight, kReportWidth, CV_8UC3, report_background());

    // --- (a) the sampled points.
    {
        cv::Mat panel = finish(surface);
        caption(panel, "(a) " + std::to_string(points.size()) + " sampled points",
                "discs shaded by their normals; the same view in every panel");
        panel.copyTo(report(report_panel(0)));
    }

    // --- (b) the concurrency points, far ones first, coloured by epsilon.
    {
        Canvas c = surface;
        c.colour = surface.colour.clone();
        fade(c, 0.35);
        std::vector<std::pair<double, std::size_t>> order;
        double eps_lo = kInf, eps_hi = -kInf;
        for (std::size_t i = 0; i < grasps.size(); ++i) {
            if (!grasps[i].concurrency) continue;
            order.emplace_back(view.project(*grasps[i].concurrency).z(), i);
            if (grasps[i].epsilon) {
                eps_lo = std::min(eps_lo, *grasps[i].epsilon);
                eps_hi = std::max(eps_hi, *grasps[i].epsilon);
            }
        }
        std::sort(order.begin(), order.end(), std::greater<>());
        for (const auto& [depth, i] : order) {
            const double t = grasps[i].epsilon && eps_hi > eps_lo
                                 ? (*grasps[i].epsilon - eps_lo) / (eps_hi - eps_lo)
                                 : 1.0;
            const cv::Point at = px(view.project(*grasps[i].concurrency));
            cv::circle(c.colour, at, 4 * s, viridis(t), cv::FILLED, cv::LINE_8);
            cv::circle(c.colour, at, 4 * s, cv::Scalar(40, 40, 40), std::max(1, s / 2 + 1),
                       cv::LINE_8);
        }
        cv::Mat panel = finish(c);
        std::set<std::array<double, 3>> distinct;
        for (const auto& entry : order) {
            const Eigen::Vector3d& q = *grasps[entry.second].concurrency;
            distinct.insert({q.x(), q.y(), q.z()});
        }
        std::string line2 = std::to_string(distinct.size()) + " distinct points";
        if (grasps_doc.contains("stats") && grasps_doc["stats"].is_object() &&
            grasps_doc["stats"].contains("num_grasps") &&
            grasps_doc["stats"]["num_grasps"].is_number_unsigned() &&
            grasps_doc["stats"]["num_grasps"].get<std::uint64_t>() > grasps.size())
            line2 += "; the document lists the best " + std::to_string(grasps.size()) + " of " +
                     std::to_string(grasps_doc["stats"]["num_grasps"].get<std::uint64_t>()) +
                     " grasps found";
        caption(panel, "(b) concurrency points of " + std::to_string(order.size()) + " grasps",
                "where the 4 lines of force of a grasp meet, coloured by its epsilon", line2);
        if (std::isfinite(eps_lo)) {
            // Colour bar: epsilon from the lowest (bottom) to the highest (top).
            const cv::Rect bar(kPanelWidth - 48, 120, 18, 220);
            for (int y = 0; y < bar.height; ++y)
                cv::line(panel, {bar.x, bar.y + y}, {bar.x + bar.width - 1, bar.y + y},
                         viridis(1.0 - static_cast<double>(y) / (bar.height - 1)), 1);
            cv::rectangle(panel, bar, cv::Scalar(60, 60, 60), 1);
            const cv::Scalar ink(40, 40, 40);
            cv::putText(panel, "eps", {bar.x - 6, bar.y - 24}, kFont, 0.5, ink, 1, cv::LINE_AA);
            cv::putText(panel, fixed(eps_hi, 3), {bar.x - 16, bar.y - 6}, kFont, 0.45, ink, 1,
                        cv::LINE_AA);
            cv::putText(panel, fixed(eps_lo, 3), {bar.x - 16, bar.y + bar.height + 18}, kFont, 0.45,
                        ink, 1, cv::LINE_AA);
        }
        panel.copyTo(report(report_panel(1)));
    }

    // --- (c), (d) the two best grasps, or the banner of an empty result.
    if (grasps.empty()) {
        const cv::Rect banner = report_banner();
        cv::Mat area = report(banner);
        area.setTo(cv::Scalar(205, 232, 255));
        cv::rectangle(area, {0, 0, banner.width, banner.height}, cv::Scalar(40, 90, 200), 6);
        cv::putText(area, "No force-closure grasp found", {60, 110}, kFont, 1.6,
                    cv::Scalar(20, 40, 170), 3, cv::LINE_AA);
        std::string reason = "the grasps document lists no grasps and gives no reason";
        if (grasps_doc.contains("reason") && grasps_doc["reason"].is_string())
            reason = grasps_doc["reason"].get<std::string>();
        int y = 190;
        for (const std::string& line : wrap(reason, 1.0, 2, banner.width - 120)) {
            if (y > banner.height - 30) break;
            cv::putText(area, line, {60, y}, kFont, 1.0, cv::Scalar(30, 30, 30), 2, cv::LINE_AA);
            y += 48;
        }
    } else {
        for (int which = 0; which < 2; ++which) {
            Canvas c = surface;
            c.colour = surface.colour.clone();
            fade(c, 0.6);
            const char* letter = which == 0 ? "(c)" : "(d)";
            if (static_cast<std::size_t>(which) >= grasps.size()) {
                cv::Mat panel = finish(c);
                caption(panel, std::string(letter) + " no second grasp",
                        "the document lists only one grasp");
                panel.copyTo(report(report_panel(2 + which)));
                continue;
            }
            const DocGrasp& g = grasps[which];
            Layer cones(c.colour), back(c.colour), front(c.colour);
            // Friction cones: apex at the contact, axis along the inward normal.
            const double base_r = cone_height_m * std::tan(half_angle_rad);
            for (int k = 0; k < 4; ++k) {
                const Eigen::Vector3d axis = g.normals[k];
                const Eigen::Vector3d e1 = axis.unitOrthogonal();
                const Eigen::Vector3d e2 = axis.cross(e1);
                std::vector<cv::Point> outline{px(view.project(g.positions[k]))};
                for (int j = 0; j < 48; ++j) {
                    const double a = 2.0 * kPi * j / 48;
                    outline.push_back(
                        px(view.project(g.positions[k] + cone_height_m * axis +
                                        base_r * (std::cos(a) * e1 + std::sin(a) * e2))));
                }
                std::vector<cv::Point> hull;
                cv::convexHull(outline, hull);
                cones.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
                    cv::fillConvexPoly(m, hull, col, cv::LINE_8);
                });
                back.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
                    cv::polylines(m, hull, true, col, s, cv::LINE_8);
                });
            }
            // Lines of action from each contact to the concurrency point, and the finger's force
            // as an arrow from the contact along that line, into its friction cone (the point
            // may lie on either side of the contact).
            if (g.concurrency) {
                for (int k = 0; k < 4; ++k) {
                    const Eigen::Vector3d to_point = *g.concurrency - g.positions[k];
                    if (to_point.norm() < 1e-12) continue;
                    draw_segment(c, view, g.positions[k], *g.concurrency, finger_bgr(k), s, front,
                                 back);
                    const Eigen::Vector3d force = to_point.dot(g.normals[k]) >= 0.0
                                                      ? to_point.normalized()
                                                      : Eigen::Vector3d(-to_point.normalized());
                    const Eigen::Vector3d tip = g.positions[k] + 0.9 * cone_height_m * force;
                    draw_segment(c, view, g.positions[k], tip, finger_bgr(k), 3 * s, front, back);
                    const Eigen::Vector3d a = view.project(g.positions[k]), b = view.project(tip);
                    const Eigen::Vector2d shaft = (b - a).head<2>();
                    if (shaft.norm() < 4.0 * s) continue;
                    const Eigen::Vector2d back_dir = -shaft.normalized() * 14.0 * s;
                    Layer& layer = c.visible(b) ? front : back;
                    for (const double turn : {-0.45, 0.45}) {
                        const Eigen::Vector2d w = Eigen::Rotation2Dd(turn) * back_dir;
                        layer.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
                            cv::line(m, px(b),
                                     cv::Point(static_cast<int>(std::lround(b.x() + w.x())),
                                               static_cast<int>(std::lround(b.y() + w.y()))),
                                     col, 3 * s, cv::LINE_8);
                        });
                    }
                }
            }
            // Contacts: discs in the finger colours with their numbers.
            for (int k = 0; k < 4; ++k) {
                const Eigen::Vector3d p = view.project(g.positions[k]);
                Layer& layer = c.visible(p) ? front : back;
                layer.draw(finger_bgr(k), [&](cv::Mat& m, const cv::Scalar& col) {
                    cv::circle(m, px(p), 11 * s, col, cv::FILLED, cv::LINE_8);
                });
                layer.draw(cv::Scalar(30, 30, 30), [&](cv::Mat& m, const cv::Scalar& col) {
                    cv::circle(m, px(p), 11 * s, col, s, cv::LINE_8);
                });
                c.texts.push_back({std::to_string(k + 1),
                                   {p.x(), p.y()},
                                   cv::Scalar(255, 255, 255),
                                   0.5,
                                   2,
                                   true});
            }
            cones.composite(c.colour, 0.22);
            back.composite(c.colour, 0.45);
            front.composite(c.colour, 1.0);
            if (g.concurrency) {
                const cv::Point at = px(view.project(*g.concurrency));
                cv::circle(c.colour, at, 7 * s, cv::Scalar(255, 255, 255), cv::FILLED);
                cv::circle(c.colour, at, 6 * s, cv::Scalar(0, 0, 0), 3 * s);
            }
            cv::Mat panel = finish(c);
            const std::string contacts = "contacts 1-4 = points " + std::to_string(g.indices[0]) +
                                         ", " + std::to_string(g.indices[1]) + ", " +
                                         std::to_string(g.indices[2]) + ", " +
                                         std::to_string(g.indices[3]) + "; friction cones of " +
                                         fixed(half_angle_rad * 180.0 / kPi, 1) + " deg";
            const std::string forces =
                g.concurrency ? "arrows: finger forces in the cones; their lines meet at the ring"
                              : "no concurrency point in the document";
            caption(panel,
                    std::string(letter) + (which == 0 ? " best grasp" : " second best grasp") +
                        ", eps = " + epsilon_text(g),
                    contacts, forces);
            cv::putText(panel, "paler: behind the surface", {20, kPanelHeight - 14}, kFont, 0.45,
                        cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
            panel.copyTo(report(report_panel(2 + which)));
        }
    }
    // The run id ties the picture to the rest of the output set.
    if (grasps_doc.contains("run_id") && grasps_doc["run_id"].is_string())
        cv::putText(report, "run " + grasps_doc["run_id"].get<std::string>(),
                    {kPanelWidth - 290, kPanelHeight - 14}, kFont, 0.4, cv::Scalar(140, 140, 140),
                    1, cv::LINE_AA);
    // Panel borders.
    cv::line(report, {kPanelWidth, 0}, {kPanelWidth, grasps.empty() ? kPanelHeight : kReportHeight},
             cv::Scalar(180, 180, 180), 2);
    if (!grasps.empty())
        cv::line(report, {0, kPanelHeight}, {kReportWidth, kPanelHeight}, cv::Scalar(180, 180, 180),
                 2);
    return report;
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary);
        if (!out) throw InputError(path, "cannot write the output file (does its folder exist?)");
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!out.flush()) {
            out.close();
            std::filesystem::remove(tmp);
            throw InputError(path, "writing the output file failed");
        }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw InputError(path, "cannot move the output into place: " + ec.message());
    }
}

void write_report_png(const std::string& path, const std::vector<Eigen::Vector3d>& points,
                      const std::vector<Eigen::Vector3d>& normals, const json& grasps_doc,
                      const ReportOptions& options) {
    const cv::Mat image = render_report(points, normals, grasps_doc, options);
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
