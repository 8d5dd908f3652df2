// fcgrasp verify GRASPS.json: re-checks every grasp of a file with the exact test.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "hand/hand.hpp"
#include "io/grasp_json.hpp"
#include "io/pcd.hpp"

namespace fcgrasp {
namespace {

std::array<Eigen::Vector3d, 4> rows(const nlohmann::json& a) {
    std::array<Eigen::Vector3d, 4> r;
    for (std::size_t i = 0; i < 4; ++i)
        r[i] = Eigen::Vector3d(a.at(i).at(0).get<double>(), a.at(i).at(1).get<double>(),
                               a.at(i).at(2).get<double>());
    return r;
}

/// Re-checks every feasible grasp's hand configuration (issue 27): forward kinematics from the
/// document's URDF against the contacts, the joint limits, and collisions with the points.pcd
/// beside the file (the searched points; a run's dense scene points are not written) and the
/// support plane. Exit 3 when one fails.
int verify_hand(const nlohmann::json& doc, const std::string& path) {
    const nlohmann::json& h = doc["hand"];
    hand::HandSpec spec;
    try {
        spec.urdf = h.at("urdf").get<std::string>();
        spec.name = h.at("name").get<std::string>();
        for (std::size_t i = 0; i < 4; ++i) spec.tips[i] = h.at("tips").at(i).get<std::string>();
        spec.tip_radius = h.at("tip_radius").get<double>();
    } catch (const nlohmann::json::exception& e) {
        throw InputError(path, std::string("hand: ") + e.what() +
                                   "; expected {name, urdf, tips: [4 links], tip_radius}");
    }
    const hand::HandModel model = hand::HandModel::load(spec);
    auto obstacles = std::make_shared<hand::Obstacles>();
    const std::filesystem::path points_pcd =
        std::filesystem::path(path).parent_path() / "points.pcd";
    const bool with_points = std::filesystem::exists(points_pcd);
    if (with_points) obstacles->add_points(read_surface_points_pcd(points_pcd.string()).positions);
    if (doc.contains("support_plane") && doc["support_plane"].is_array())
        obstacles->set_table(Eigen::Vector4d(
            doc["support_plane"][0].get<double>(), doc["support_plane"][1].get<double>(),
            doc["support_plane"][2].get<double>(), doc["support_plane"][3].get<double>()));
    obstacles->finish();
    std::size_t checked = 0;
    for (std::size_t k = 0; k < doc["grasps"].size(); ++k) {
        const nlohmann::json& g = doc["grasps"][k];
        if (!g.contains("hand") || !g["hand"].value("feasible", false)) continue;
        const nlohmann::json& e = g["hand"];
        HandPlacement placement;
        placement.cause = HandPlacement::kFeasible;
        for (std::size_t i = 0; i < 4; ++i) {
            const std::string tip = e.at("fingers").at(i).get<std::string>();
            const auto at = std::find(spec.tips.begin(), spec.tips.end(), tip);
            if (at == spec.tips.end())
                throw InputError(path, "grasps[" + std::to_string(k) + "].hand.fingers: '" + tip +
                                           "' is not one of the hand's tips");
            placement.fingers[i] = static_cast<int>(at - spec.tips.begin());
        }
        for (std::size_t i = 0; i < 7; ++i) placement.palm_pose[i] = e.at("palm_pose").at(i);
        placement.joints = e.at("joints").get<std::vector<double>>();
        if (e.contains("pregrasp_joints") && e["pregrasp_joints"].is_array())
            placement.pregrasp_joints = e["pregrasp_joints"].get<std::vector<double>>();
        const std::string why = hand::recheck(model, *obstacles, rows(g.at("positions")),
                                              rows(g.at("normals")), placement);
        if (!why.empty()) {
            std::cerr << "fcgrasp: error: " << path << ": grasps[" << k
                      << "].hand fails its re-check: " << why << std::endl;
            return 3;
        }
        ++checked;
    }
    std::cout << "hand " << spec.name << ": " << checked
              << " configurations re-checked (forward kinematics, joint limits, collisions with "
              << (with_points ? "points.pcd" : "no points (no points.pcd beside the file)")
              << (doc.contains("support_plane") ? " and the support plane" : "") << ")"
              << std::endl;
    return 0;
}

}  // namespace

Command add_verify_command(CLI::App& app) {
    auto path = std::make_shared<std::string>();
    auto edges = std::make_shared<int>(0);
    CLI::App* cmd = app.add_subcommand(
        "verify",
        "Re-check every grasp of a fcgrasp.grasps/1 file with the exact force-closure "
        "test; exit 0 if all pass, 3 if any fails");
    cmd->add_option("grasps", *path, "grasps JSON")->required();
    cmd->add_option("--cone-edges", *edges,
                    "edges of the inscribed linearized cones, >= 16 (default: the file's "
                    "parameters.cone_edges, else 16)");
    return [path, edges]() {
        const nlohmann::json doc = read_json(*path);
        const VerifyOutcome v = verify_grasps_document(doc, *path, *edges);
        const std::size_t passed =
            static_cast<std::size_t>(std::count(v.passed.begin(), v.passed.end(), true));
        std::vector<std::size_t> failed;
        for (std::size_t i = 0; i < v.passed.size(); ++i)
            if (!v.passed[i]) failed.push_back(i);
        const std::size_t total = v.passed.size();
        const ForceClosureParams fc = v.params;
        std::cout << "verified " << passed << "/" << total << " force closure (" << fc.cone_edges
                  << "-edge inscribed cones, half angle " << fc.half_angle_deg << " deg)"
                  << std::endl;
        if (!failed.empty()) {
            std::cerr << "fcgrasp: error: " << *path << ": " << failed.size()
                      << " grasps fail the exact test, the first is grasps[" << failed.front()
                      << "]" << std::endl;
            return 3;
        }
        return doc.contains("hand") ? verify_hand(doc, *path) : 0;
    };
}

}  // namespace fcgrasp
