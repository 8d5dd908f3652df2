// The report picture, on grasps planned on a small torus.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "io/grasp_json.hpp"
#include "pipeline/sources/torus.hpp"
#include "report/report.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

/// 300 torus points and the document of a shallow search on them (deterministic: seeded).
struct Planned {
    SurfacePoints points;
    nlohmann::json doc;
};

const Planned& planned() {
    static const Planned p = [] {
        TorusParams tp;
        tp.count = 300;
        Planned out;
        out.points = sample_torus(tp);
        PlanParams plan;
        plan.search.depth = 2;
        plan.search.samples_per_cell = 4;
        plan.output_grasps = 20;
        out.doc = grasps_document(out.points, plan, plan_grasps(out.points, plan));
        return out;
    }();
    return p;
}

nlohmann::json empty_doc(const std::string& reason) {
    return {{"format", "fcgrasp.grasps/1"},
            {"units", "m"},
            {"grasps", nlohmann::json::array()},
            {"reason", reason}};
}

std::size_t distinct_colours(const cv::Mat& image) {
    std::set<std::uint32_t> seen;
    for (int v = 0; v < image.rows; ++v)
        for (int u = 0; u < image.cols; ++u) {
            const cv::Vec3b c = image.at<cv::Vec3b>(v, u);
            seen.insert(c[0] | (c[1] << 8) | (c[2] << 16));
        }
    return seen.size();
}

std::size_t count_if_pixel(const cv::Mat& image, const std::function<bool(cv::Vec3b)>& f) {
    std::size_t n = 0;
    for (int v = 0; v < image.rows; ++v)
        for (int u = 0; u < image.cols; ++u) n += f(image.at<cv::Vec3b>(v, u)) ? 1 : 0;
    return n;
}

/// Pixels of the finger's hue, at full strength or paled over grey or white: the finger colour's
/// dominant channel (or, for orange, red over green over blue) clearly above the others.
std::size_t finger_pixels(const cv::Mat& image, int finger) {
    return count_if_pixel(image, [finger](cv::Vec3b bgr) {
        const int b = bgr[0], g = bgr[1], r = bgr[2];
        switch (finger) {
            case 0:
                return r - std::max(g, b) > 60 && g - b < 30;  // red
            case 1:
                return b - std::max(r, g) > 60;  // blue
            case 2:
                return g - std::max(r, b) > 45;  // green
            default:
                return r - g > 40 && g - b > 40;  // orange
        }
    });
}

bool is_background(cv::Vec3b c) { return c == cv::Vec3b(255, 255, 255); }

TEST(Report, HasTheDocumentedSizeAndFourDrawnPanels) {
    const Planned& p = planned();
    ASSERT_GE(p.doc["grasps"].size(), 2u);
    const cv::Mat image = render_report(p.points.positions, p.points.normals, p.doc);
    ASSERT_EQ(image.cols, kReportWidth);
    ASSERT_EQ(image.rows, kReportHeight);
    ASSERT_EQ(image.type(), CV_8UC3);
    EXPECT_EQ(kReportWidth, 2 * kPanelWidth);
    EXPECT_EQ(kReportHeight, 2 * kPanelHeight);
    for (int i = 0; i < 4; ++i) EXPECT_GT(distinct_colours(image(report_panel(i))), 200u) << i;
}

TEST(Report, PanelAShowsShadedPoints) {
    const Planned& p = planned();
    const cv::Mat image = render_report(p.points.positions, p.points.normals, p.doc);
    // Below the caption: a good part of the panel is covered by the surface, in many greys.
    const cv::Rect a = report_panel(0);
    const cv::Mat body = image(cv::Rect(a.x, a.y + 90, a.width, a.height - 90));
    const std::size_t covered = count_if_pixel(body, [](cv::Vec3b c) { return !is_background(c); });
    EXPECT_GT(covered, static_cast<std::size_t>(body.total() / 10));
    std::set<int> greys;
    for (int v = 0; v < body.rows; ++v)
        for (int u = 0; u < body.cols; ++u) greys.insert(body.at<cv::Vec3b>(v, u)[1]);
    EXPECT_GT(greys.size(), 60u);
    // No finger colour among the points.
    for (int k = 0; k < 4; ++k) EXPECT_EQ(finger_pixels(image(a), k), 0u) << k;
}

TEST(Report, BestGraspPanelsShowTheFourFingerColours) {
    const Planned& p = planned();
    const cv::Mat image = render_report(p.points.positions, p.points.normals, p.doc);
    for (int panel : {2, 3})
        for (int k = 0; k < 4; ++k)
            EXPECT_GT(finger_pixels(image(report_panel(panel)), k), 100u)
                << "panel " << panel << " finger " << k;
}

/// Lavender pixels (inferred_bgr(), shaded or faded): blue over red over green.
std::size_t inferred_pixels(const cv::Mat& image) {
    return count_if_pixel(
        image, [](cv::Vec3b c) { return c[0] - c[1] > 30 && c[2] - c[1] > 15 && c[0] >= c[2]; });
}

// Issue 10: inferred points are drawn in their own colour, with a legend, and a contact the
// document says is not observed is hollow.
TEST(Report, InferredPointsAndContactsAreDrawnApart) {
    const Planned& p = planned();
    const cv::Mat plain = render_report(p.points.positions, p.points.normals, p.doc);
    std::vector<std::uint8_t> inferred(p.points.size(), 0);
    for (std::size_t i = 0; i < inferred.size(); ++i) inferred[i] = p.points.positions[i].x() > 0;
    nlohmann::json doc = p.doc;
    doc["grasps"][0]["observed"] = {false, true, true, true};
    const cv::Mat marked = render_report(p.points.positions, p.points.normals, doc, {}, inferred);
    const cv::Rect a = report_panel(0);
    const cv::Rect body(a.x, a.y + 90, a.width, a.height - 140);  // no caption, no legend
    EXPECT_EQ(inferred_pixels(plain(body)), 0u);
    EXPECT_GT(inferred_pixels(marked(body)), 2000u);
    // The legend row of (a).
    const cv::Rect legend(a.x, a.y + a.height - 52, 400, 24);
    EXPECT_EQ(inferred_pixels(plain(legend)), 0u);
    EXPECT_GT(inferred_pixels(marked(legend)), 50u);
    // The hollow contact 1 of the best grasp: fewer red pixels above the legend, still many.
    const cv::Rect cd = report_panel(2);
    const cv::Rect above(cd.x, cd.y + 90, cd.width, cd.height - 140);
    const std::size_t filled = finger_pixels(plain(above), 0),
                      hollow = finger_pixels(marked(above), 0);
    EXPECT_LT(hollow, filled);
    EXPECT_GT(hollow, 100u);
    // A mask that does not fit the points is an error.
    EXPECT_THROW(render_report(p.points.positions, p.points.normals, doc, {},
                               std::vector<std::uint8_t>(3, 0)),
                 InputError);
}

TEST(Report, OneGraspLeavesPanelDWithoutFingers) {
    const Planned& p = planned();
    nlohmann::json doc = p.doc;
    doc["grasps"] = nlohmann::json::array({p.doc["grasps"][0]});
    const cv::Mat image = render_report(p.points.positions, p.points.normals, doc);
    for (int k = 0; k < 4; ++k) {
        EXPECT_GT(finger_pixels(image(report_panel(2)), k), 100u) << k;
        EXPECT_EQ(finger_pixels(image(report_panel(3)), k), 0u) << k;
    }
}

TEST(Report, EmptyResultDrawsTheBannerWithTheReason) {
    const Planned& p = planned();
    const std::string reason =
        "no 4 friction cones met at a sampled point with positively spanning forces in the 27 "
        "cells searched; try more samples per cell, a larger half angle or more points, and "
        "otherwise check that the normals point into the object";
    const cv::Mat image = render_report(p.points.positions, p.points.normals, empty_doc(reason));
    ASSERT_EQ(image.size(), cv::Size(kReportWidth, kReportHeight));
    const cv::Mat banner = image(report_banner());
    EXPECT_EQ(count_if_pixel(banner, is_background), 0u);
    // Panels (a) and (b) are still drawn.
    EXPECT_GT(distinct_colours(image(report_panel(0))), 200u);
    EXPECT_GT(distinct_colours(image(report_panel(1))), 50u);

    // The reason's text: dark ink below the heading, on more than one line, within the banner.
    auto ink = [](cv::Vec3b c) { return c[0] < 90 && c[1] < 90 && c[2] < 90; };
    const cv::Mat text = banner(cv::Rect(0, 150, banner.cols, banner.rows - 150));
    const cv::Mat third_line = banner(cv::Rect(0, 150 + 2 * 48, banner.cols, 48));
    const cv::Mat right_edge = banner(cv::Rect(banner.cols - 50, 0, 44, banner.rows - 10));
    EXPECT_GT(count_if_pixel(text, ink), 2000u);
    EXPECT_GT(count_if_pixel(third_line, ink), 200u);
    EXPECT_EQ(count_if_pixel(right_edge, ink), 0u);

    const cv::Mat blank =
        render_report(p.points.positions, p.points.normals, empty_doc(""))(report_banner());
    EXPECT_EQ(count_if_pixel(blank(cv::Rect(0, 150, banner.cols, banner.rows - 150)), ink), 0u);
}

TEST(Report, RejectsDocumentsThatDoNotFitThePoints) {
    const Planned& p = planned();
    auto expect_error = [&](const nlohmann::json& doc, const std::string& message_part) {
        try {
            render_report(p.points.positions, p.points.normals, doc);
            ADD_FAILURE() << "no error for " << message_part;
        } catch (const InputError& e) {
            EXPECT_EQ(e.subject(), "report");
            EXPECT_NE(e.message().find(message_part), std::string::npos) << e.message();
        }
    };
    nlohmann::json doc = p.doc;
    doc["format"] = "something/2";
    expect_error(doc, "not a fcgrasp.grasps/1 document");
    doc = p.doc;
    doc["grasps"][0]["indices"][2] = 300;
    expect_error(doc, "has 300 points but grasp 0 of the grasps document uses point 300");
    doc = p.doc;
    doc["grasps"][1]["positions"][0][0] = 5.0;
    expect_error(doc, "contact 0 of grasp 1");
    doc = p.doc;
    doc["grasps"][0]["normals"].erase(3);
    expect_error(doc, "grasp 0: \"normals\" must hold 4 entries");
    doc = p.doc;
    doc["parameters"].erase("half_angle_deg");
    expect_error(doc, "parameters.half_angle_deg");
}

TEST(Report, ColourBarOfPanelBIsViridisFromLowToHighEpsilon) {
    const Planned& p = planned();
    const cv::Mat panel =
        render_report(p.points.positions, p.points.normals, p.doc)(report_panel(1));
    // The bar is 220 rows from y = 120, inside a 1-pixel frame; row y has 1 - (y - 120) / 219.
    const int x = kPanelWidth - 40;
    for (int y : {121, 200, 338}) {
        const cv::Scalar expected = viridis_bgr(1.0 - (y - 120) / 219.0);
        const cv::Vec3b got = panel.at<cv::Vec3b>(y, x);
        for (int k = 0; k < 3; ++k) EXPECT_EQ(got[k], expected[k]) << "row " << y;
    }
}

TEST(Report, RejectsPointsWithoutMatchingNormals) {
    const Planned& p = planned();
    std::vector<Eigen::Vector3d> normals = p.points.normals;
    normals.pop_back();
    try {
        render_report(p.points.positions, normals, p.doc);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "report");
        EXPECT_EQ(e.message(), "300 points but 299 normals");
    }
    EXPECT_THROW(render_report({}, {}, p.doc), InputError);
}

class ReportFiles : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::path(::testing::TempDir()) /
               ("fcgrasp_report_" + name + "_" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    bool only_file_is(const std::string& name) const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
        return names == std::vector<std::string>{name};
    }
    fs::path dir_;
};

TEST_F(ReportFiles, PngIsWrittenAtomically) {
    const Planned& p = planned();
    write_report_png(path("fig.png"), p.points.positions, p.points.normals, p.doc);
    const cv::Mat read = cv::imread(path("fig.png"), cv::IMREAD_COLOR);
    ASSERT_FALSE(read.empty());
    EXPECT_EQ(read.size(), cv::Size(kReportWidth, kReportHeight));
    const cv::Mat drawn = render_report(p.points.positions, p.points.normals, p.doc);
    EXPECT_EQ(cv::norm(read, drawn, cv::NORM_INF), 0.0);  // PNG is lossless
    EXPECT_TRUE(only_file_is("fig.png"));  // the temporary was renamed, not left behind

    const std::string bad = path("no_such_folder/fig.png");
    try {
        write_report_png(bad, p.points.positions, p.points.normals, p.doc);
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), bad);
    }
    EXPECT_FALSE(fs::exists(bad));
}

}  // namespace
}  // namespace fcgrasp
