// Optional outputs of a run: a failure becomes a warning naming the file and what went wrong.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "grasp/error.hpp"
#include "pipeline/optional_output.hpp"
#include "report/report.hpp"

namespace fcgrasp {
namespace {

TEST(OptionalOutput, SuccessAddsNoWarning) {
    std::vector<std::string> warnings;
    int calls = 0;
    EXPECT_TRUE(write_optional_output(
        "grasps.ply", [&] { ++calls; }, warnings));
    EXPECT_EQ(calls, 1);
    EXPECT_TRUE(warnings.empty());
}

TEST(OptionalOutput, AFailedPictureBecomesAWarningWithItsReason) {
    // A document that does not fit the points: render_report throws, the caller goes on.
    const nlohmann::json doc = {{"format", "fcgrasp.grasps/1"},
                                {"parameters", {{"half_angle_deg", 10}}},
                                {"grasps",
                                 {{{"indices", {0, 1, 2, 9}},
                                   {"positions", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
                                   {"normals", {{1, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}}},
                                   {"epsilon", 0.1}}}}};
    const std::vector<Eigen::Vector3d> points{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const std::vector<Eigen::Vector3d> normals{{1, 0, 0}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    std::vector<std::string> warnings{"grasps.ply: earlier"};
    EXPECT_FALSE(write_optional_output(
        "report.png", [&] { write_report_png("/nonexistent/report.png", points, normals, doc); },
        warnings));
    ASSERT_EQ(warnings.size(), 2u);
    EXPECT_EQ(warnings[0], "grasps.ply: earlier");
    EXPECT_EQ(warnings[1],
              "report.png: report: has 4 points but grasp 0 of the grasps document uses point 9; "
              "use the points the grasps were planned on");
}

TEST(OptionalOutput, AnyExceptionIsCaught) {
    std::vector<std::string> warnings;
    EXPECT_FALSE(write_optional_output(
        "a.png", [] { throw std::runtime_error("disk full"); }, warnings));
    EXPECT_FALSE(write_optional_output(
        "b.png", [] { throw 42; }, warnings));
    EXPECT_EQ(warnings, (std::vector<std::string>{"a.png: disk full", "b.png: unknown error"}));
}

}  // namespace
}  // namespace fcgrasp
