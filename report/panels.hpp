#pragma once
/// The panels of the report picture (report.hpp describes them), each drawn alone at its final
/// size (kPanelWidth x kPanelHeight, 8-bit BGR), and the banner of an empty result.
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "report/grasps_document.hpp"
#include "report/scene.hpp"

namespace fcgrasp {

/// (a): the `num_points` sampled points of the scene, shaded by their normals; with inferred
/// points, their count in the caption and draw_surface_legend().
cv::Mat draw_points_panel(const ReportScene& scene, std::size_t num_points);

/// The key of the surface's two colours, observed and inferred, at the panel's bottom left.
void draw_surface_legend(cv::Mat& panel);

/// (b): the concurrency points of `grasps` over the faded surface, far ones first, coloured by
/// epsilon (viridis from the lowest to the highest, with a colour bar; grasps without epsilon at
/// the top colour). `num_grasps_found` (the document's stats.num_grasps, 0 if unknown) is
/// mentioned when it exceeds the grasps listed.
cv::Mat draw_concurrency_panel(const ReportScene& scene, const std::vector<DocGrasp>& grasps,
                               std::uint64_t num_grasps_found);

/// (c) for `which` = 0, (d) for `which` = 1: grasp `which` of `grasps` (best first) with its four
/// contacts in the finger colours (numbered 1..4), its friction cones and its lines of force to
/// the concurrency point, or a note when the document lists no such grasp.
cv::Mat draw_grasp_panel(const ReportScene& scene, const std::vector<DocGrasp>& grasps, int which);

/// Fills `area` (the banner, report_banner()) with the heading of an empty result and `reason`
/// wrapped to fit; lines that do not fit are left out.
void draw_empty_banner(cv::Mat& area, const std::string& reason);

}  // namespace fcgrasp
