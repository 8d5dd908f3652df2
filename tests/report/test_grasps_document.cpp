// The checks of a grasps document and the reading of its grasps, on a hand-built document.
#include <gtest/gtest.h>

#include <string>

#include "grasp/error.hpp"
#include "report/grasps_document.hpp"

namespace fcgrasp {
namespace {

using nlohmann::json;

/// Four points at the corners of a unit square in z = 0 and one grasp on them.
std::vector<Eigen::Vector3d> square() { return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}; }

json one_grasp_doc() {
    return {{"format", "fcgrasp.grasps/1"},
            {"parameters", {{"half_angle_deg", 10}}},
            {"grasps",
             {{{"indices", {0, 1, 2, 3}},
               {"positions", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}},
               {"normals", {{0, 0, 2}, {0, 0, -1}, {1, 0, 0}, {0, 3, 4}}},
               {"concurrency_point", {0.5, 0.5, 0.25}},
               {"epsilon", 0.125}}}}};
}

/// The message of the InputError that check_grasps_document() throws for `doc` with subject
/// "doc.json", or "" when it accepts the document.
std::string document_error(const json& doc) {
    try {
        check_grasps_document(doc, "doc.json");
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "doc.json");
        return e.message();
    }
    return "";
}

TEST(GraspsDocument, AcceptsAWellFormedDocument) {
    EXPECT_EQ(document_error(one_grasp_doc()), "");
    EXPECT_NO_THROW(check_grasps_points(one_grasp_doc(), square(), "points.pcd"));
    // No grasps: no half angle needed.
    EXPECT_EQ(document_error({{"format", "fcgrasp.grasps/1"}, {"grasps", json::array()}}), "");
}

TEST(GraspsDocument, RejectsEachBrokenRuleWithItsMessage) {
    EXPECT_EQ(document_error(json(5)),
              "not a fcgrasp.grasps/1 document nor /2 (no \"format\": \"fcgrasp.grasps/1\" or "
              "\"fcgrasp.grasps/2\")");
    json doc = one_grasp_doc();
    doc["grasps"] = json::object();
    EXPECT_EQ(document_error(doc), "\"grasps\" must be an array");
    doc = one_grasp_doc();
    doc["parameters"]["half_angle_deg"] = 90;
    EXPECT_EQ(document_error(doc), "parameters.half_angle_deg must be a number in (0, 90)");
    doc = one_grasp_doc();
    doc["grasps"][0]["indices"].erase(3);
    EXPECT_EQ(document_error(doc), "grasp 0: \"indices\" must hold 4 entries");
    doc = one_grasp_doc();
    doc["grasps"][0]["indices"][1] = -1;
    EXPECT_EQ(document_error(doc), "grasp 0: indices must be integers >= 0");
    doc = one_grasp_doc();
    doc["grasps"][0]["positions"][2][1] = "1";
    EXPECT_EQ(document_error(doc), "grasp 0: positions and normals must be 3 finite numbers each");
    doc = one_grasp_doc();
    doc["grasps"][0]["normals"][2] = {0, 0, 0};
    EXPECT_EQ(document_error(doc), "grasp 0: normal 2 is zero");
    doc = one_grasp_doc();
    doc["grasps"][0].erase("epsilon");
    EXPECT_EQ(document_error(doc), "grasp 0: \"epsilon\" must be a number or null");
    doc = one_grasp_doc();
    doc["grasps"][0]["concurrency_point"] = {1, 2};
    EXPECT_EQ(document_error(doc),
              "grasp 0: \"concurrency_point\" must be null or 3 finite numbers");
    doc = one_grasp_doc();
    doc["grasps"][0]["forces"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    EXPECT_EQ(document_error(doc), "grasp 0: \"forces\" must hold 4 vectors of 3 finite numbers");
    doc = one_grasp_doc();
    doc["grasps"].push_back(7);
    EXPECT_EQ(document_error(doc), "grasp 1 is not an object");
}

TEST(GraspsDocument, RejectsPointsTheGraspsWereNotPlannedOn) {
    try {
        check_grasps_points(one_grasp_doc(), {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, "points.pcd");
        ADD_FAILURE() << "no error for 3 points";
    } catch (const InputError& e) {
        EXPECT_EQ(e.subject(), "points.pcd");
        EXPECT_EQ(e.message(),
                  "has 3 points but grasp 0 of the grasps document uses point 3; use the points "
                  "the grasps were planned on");
    }
    std::vector<Eigen::Vector3d> moved = square();
    moved[1].x() += 1e-3;
    try {
        check_grasps_points(one_grasp_doc(), moved, "points.pcd");
        ADD_FAILURE() << "no error for a moved point";
    } catch (const InputError& e) {
        EXPECT_EQ(e.message(),
                  "point 1 is at (1.001000, 0.000000, 0.000000) but contact 1 of grasp 0 of the "
                  "grasps document is at (1.000000, 0.000000, 0.000000); use the points the "
                  "grasps were planned on");
    }
    // Within 1e-6 m is the same point.
    moved = square();
    moved[1].x() += 5e-7;
    EXPECT_NO_THROW(check_grasps_points(one_grasp_doc(), moved, "points.pcd"));
}

TEST(GraspsDocument, ReadsTheGraspsWithUnitNormals) {
    json doc = one_grasp_doc();
    doc["grasps"].push_back(doc["grasps"][0]);
    doc["grasps"][1]["concurrency_point"] = nullptr;
    doc["grasps"][1]["epsilon"] = nullptr;
    const std::vector<DocGrasp> grasps = read_grasps(doc);
    ASSERT_EQ(grasps.size(), 2u);
    const DocGrasp& g = grasps[0];
    EXPECT_EQ(g.indices, (std::array<std::uint64_t, 4>{0, 1, 2, 3}));
    EXPECT_EQ(g.positions[2], Eigen::Vector3d(1, 1, 0));
    EXPECT_EQ(g.normals[0], Eigen::Vector3d(0, 0, 1));
    EXPECT_NEAR((g.normals[3] - Eigen::Vector3d(0, 0.6, 0.8)).norm(), 0.0, 1e-15);
    ASSERT_TRUE(g.concurrency.has_value());
    EXPECT_EQ(*g.concurrency, Eigen::Vector3d(0.5, 0.5, 0.25));
    ASSERT_TRUE(g.epsilon.has_value());
    EXPECT_EQ(*g.epsilon, 0.125);
    EXPECT_FALSE(grasps[1].concurrency.has_value());
    EXPECT_FALSE(grasps[1].epsilon.has_value());
    EXPECT_FALSE(g.forces.has_value());
    // A refined grasp without a concurrency point keeps its equilibrium forces for the picture.
    doc["grasps"][1]["forces"] = {{0, 0, 0.25}, {0, 0, 0.25}, {0, 0, -0.25}, {0, 0, -0.25}};
    const std::vector<DocGrasp> again = read_grasps(doc);
    ASSERT_TRUE(again[1].forces.has_value());
    EXPECT_EQ((*again[1].forces)[2], Eigen::Vector3d(0, 0, -0.25));
}

}  // namespace
}  // namespace fcgrasp
