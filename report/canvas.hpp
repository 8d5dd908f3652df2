#pragma once
/// Drawing a panel with depth: the points as z-buffered discs, then overlays split into what is in
/// front of the surface and what is hidden behind it (drawn paler), at a supersampled resolution
/// scaled down at the end.
#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "report/view.hpp"

namespace fcgrasp {

/// One panel at render resolution (`supersample` times the final size): the surface's colour
/// and depth, and the texts drawn after scaling down.
struct Canvas {
    /// A canvas of the background colour and no surface (depth +inf everywhere).
    /// `final_size` is the panel's size in final pixels, `supersample` >= 1.
    Canvas(cv::Size final_size, int supersample);

    /// A text placed in render pixels, drawn at final resolution by finish().
    struct Text {
        std::string text;
        cv::Point2d at_render;
        cv::Scalar colour;
        double font_scale;
        int thickness;
        /// Centred on `at_render` rather than starting there.
        bool centred;
    };

    /// The panel's size, final pixels.
    cv::Size final_size;
    /// Render pixels per final pixel.
    int s = 1;
    /// CV_8UC3 BGR, render pixels.
    cv::Mat colour;
    /// CV_64F, depth of the surface (as View::project()), metres; +inf where there is none.
    cv::Mat depth;
    /// Metres: an element up to this far behind the surface still counts as visible (it lies on
    /// the surface's discs).
    double depth_tolerance = 0.0;
    std::vector<Text> texts;

    /// Whether the projected point `uvd` (View::project()) is in front of the surface; points
    /// outside the canvas are visible.
    bool visible(const Eigen::Vector3d& uvd) const;
};

/// A copy of `canvas` whose colour is its own, blended towards the background keeping `keep` in
/// [0, 1] of it: the surface as a faded backdrop. The depth is shared (read-only).
Canvas faded_copy(const Canvas& canvas, double keep);

/// An overlay drawn over a canvas with one opacity: colour and coverage are drawn together, so
/// overlapping shapes of the layer do not darken each other.
class Layer {
  public:
    /// An empty layer of the size of `like`.
    explicit Layer(const cv::Mat& like);

    /// Draws with `draw(cv::Mat& target, const cv::Scalar& colour)` once into the colour (with
    /// `colour`) and once into the coverage.
    template <class Draw>
    void draw(const cv::Scalar& colour, Draw&& draw_fn) {
        draw_fn(colour_, colour);
        draw_fn(alpha_, cv::Scalar(255));
    }

    /// Blends the layer into `target` (CV_8UC3, the layer's size) at `opacity` in [0, 1].
    void composite(cv::Mat& target, double opacity) const;

  private:
    cv::Mat colour_, alpha_;
};

/// The nearest pixel of a projected point (View::project()).
cv::Point to_pixel(const Eigen::Vector3d& uvd);

/// Draws `points` (world, metres) as discs of radius `radius_m` (at least 1.5 final pixels)
/// perpendicular to their `normals` (unit, inward, same size), z-buffered into the canvas's
/// depth, shaded by the normal (two-sided Lambert) with a darker rim so single points stay
/// visible. Points with a nonzero `inferred` entry (empty = none) are tinted inferred_bgr().
void draw_surface(Canvas& canvas, const View& view, const std::vector<Eigen::Vector3d>& points,
                  const std::vector<Eigen::Vector3d>& normals, double radius_m,
                  const std::vector<std::uint8_t>& inferred = {});

/// Draws the world segment a-b (metres) into `front` where it is visible on `canvas` and into
/// `back` where the surface hides it.
void draw_segment(const Canvas& canvas, const View& view, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b, const cv::Scalar& colour, int thickness, Layer& front,
                  Layer& back);

/// The canvas scaled down to its final size (area averaging: the antialiasing) with its texts.
cv::Mat finish(const Canvas& canvas);

}  // namespace fcgrasp
