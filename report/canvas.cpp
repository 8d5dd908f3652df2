#include "report/canvas.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "report/colours.hpp"
#include "report/text.hpp"

namespace fcgrasp {

Canvas::Canvas(cv::Size final_size_px, int supersample)
    : final_size(final_size_px),
      s(supersample),
      colour(s * final_size.height, s * final_size.width, CV_8UC3, report_background()),
      depth(colour.size(), CV_64F, cv::Scalar(std::numeric_limits<double>::infinity())) {}

bool Canvas::visible(const Eigen::Vector3d& uvd) const {
    const int u = static_cast<int>(std::floor(uvd.x()));
    const int v = static_cast<int>(std::floor(uvd.y()));
    if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return true;
    return uvd.z() <= depth.at<double>(v, u) + depth_tolerance;
}

Canvas faded_copy(const Canvas& canvas, double keep) {
    Canvas out = canvas;
    // A new buffer: `out.colour` still shares the pixels of `canvas.colour` here.
    out.colour = cv::Mat();
    const cv::Mat white(canvas.colour.size(), CV_8UC3, report_background());
    cv::addWeighted(canvas.colour, keep, white, 1.0 - keep, 0.0, out.colour);
    return out;
}

Layer::Layer(const cv::Mat& like)
    : colour_(like.size(), CV_8UC3, cv::Scalar::all(0)),
      alpha_(like.size(), CV_8U, cv::Scalar(0)) {}

void Layer::composite(cv::Mat& target, double opacity) const {
    for (int v = 0; v < target.rows; ++v) {
        auto* t = target.ptr<cv::Vec3b>(v);
        const auto* c = colour_.ptr<cv::Vec3b>(v);
        const auto* a = alpha_.ptr<std::uint8_t>(v);
        for (int u = 0; u < target.cols; ++u) {
            if (a[u] == 0) continue;
            const double w = opacity * a[u] / 255.0;
            for (int k = 0; k < 3; ++k)
                t[u][k] = cv::saturate_cast<std::uint8_t>((1.0 - w) * t[u][k] + w * c[u][k]);
        }
    }
}

cv::Point to_pixel(const Eigen::Vector3d& uvd) {
    return {static_cast<int>(std::lround(uvd.x())), static_cast<int>(std::lround(uvd.y()))};
}

void draw_surface(Canvas& canvas, const View& view, const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, double radius_m,
                  const std::vector<std::uint8_t>& inferred) {
    const cv::Scalar tint = inferred_bgr();
    const Eigen::Vector3d light = Eigen::Vector3d(-0.3, 0.4, 1.0).normalized();
    const double r_px = std::max(1.5 * canvas.s, radius_m * view.scale);
    const double r_m = r_px / view.scale;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d c = view.project(points[i]);
        Eigen::Vector3d n = view.R_view_world * (-normals[i]);  // outward, view frame
        if (n.z() < 0.0) n = -n;
        // Clamped so discs seen edge-on do not grow without bound in depth.
        const double nz = std::max(n.z(), 0.25);
        const double shade = 0.35 + 0.65 * std::max(0.0, n.dot(light));
        const bool guessed = i < inferred.size() && inferred[i] != 0;
        // Grey for observed surface; inferred_bgr() (at full light) for completed surface.
        const double b = guessed ? tint[0] / 215.0 : 1.02, gr = guessed ? tint[1] / 215.0 : 1.0,
                     r = guessed ? tint[2] / 215.0 : 0.95;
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
                    cv::saturate_cast<std::uint8_t>(g * b), cv::saturate_cast<std::uint8_t>(g * gr),
                    cv::saturate_cast<std::uint8_t>(g * r));
            }
        }
    }
}

void draw_segment(const Canvas& canvas, const View& view, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b, const cv::Scalar& colour, int thickness, Layer& front,
                  Layer& back) {
    const Eigen::Vector3d pa = view.project(a), pb = view.project(b);
    // One visibility sample per render pixel along the segment; runs of equal visibility are
    // drawn as single lines.
    const int steps = std::max(1, static_cast<int>(std::ceil((pb - pa).head<2>().norm())));
    int run_start = 0;
    bool run_visible = canvas.visible(pa);
    auto flush = [&](int end) {
        const Eigen::Vector3d p0 = pa + (pb - pa) * (static_cast<double>(run_start) / steps);
        const Eigen::Vector3d p1 = pa + (pb - pa) * (static_cast<double>(end) / steps);
        Layer& layer = run_visible ? front : back;
        layer.draw(colour, [&](cv::Mat& m, const cv::Scalar& c) {
            cv::line(m, to_pixel(p0), to_pixel(p1), c, thickness, cv::LINE_8);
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

cv::Mat finish(const Canvas& canvas) {
    cv::Mat out;
    cv::resize(canvas.colour, out, canvas.final_size, 0, 0, cv::INTER_AREA);
    for (const Canvas::Text& t : canvas.texts) {
        cv::Point at(static_cast<int>(std::lround(t.at_render.x / canvas.s)),
                     static_cast<int>(std::lround(t.at_render.y / canvas.s)));
        if (t.centred) {
            int baseline = 0;
            const cv::Size size =
                cv::getTextSize(t.text, kReportFont, t.font_scale, t.thickness, &baseline);
            at.x -= size.width / 2;
            at.y += size.height / 2;
        }
        cv::putText(out, t.text, at, kReportFont, t.font_scale, t.colour, t.thickness, cv::LINE_AA);
    }
    return out;
}

}  // namespace fcgrasp
