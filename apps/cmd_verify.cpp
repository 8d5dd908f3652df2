// fcgrasp verify GRASPS.json: re-checks every grasp of a file with the exact test.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "grasp/error.hpp"
#include "grasp/force_closure.hpp"
#include "io/grasp_json.hpp"

namespace fcgrasp {
namespace {

std::array<Eigen::Vector3d, 4> rows4(const nlohmann::json& a, const std::string& path,
                                     const std::string& what) {
    if (!a.is_array() || a.size() != 4)
        throw InputError(path, what + " must be a list of 4 [x, y, z] triples");
    std::array<Eigen::Vector3d, 4> out;
    for (int i = 0; i < 4; ++i) {
        const auto& r = a[i];
        if (!r.is_array() || r.size() != 3 || !r[0].is_number() || !r[1].is_number() ||
            !r[2].is_number())
            throw InputError(path, what + "[" + std::to_string(i) + "] must be [x, y, z]");
        out[i] = Eigen::Vector3d(r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
        if (!out[i].allFinite())
            throw InputError(path, what + "[" + std::to_string(i) + "] is not finite");
    }
    return out;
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
        if (!doc.is_object() || !doc.contains("format") || doc["format"] != "fcgrasp.grasps/1")
            throw InputError(*path, "not a fcgrasp.grasps/1 file (\"format\" is missing or wrong)");
        ForceClosureParams fc;
        const nlohmann::json params = doc.contains("parameters") && doc["parameters"].is_object()
                                          ? doc["parameters"]
                                          : nlohmann::json::object();
        // The cone model the grasps were ranked with, so that verify re-checks the same grasps.
        fc.cone_edges = 16;
        for (const char* key : {"cone_edges", "verify_cone_edges"})
            if (params.contains(key) && params[key].is_number_integer()) {
                fc.cone_edges = params[key].get<int>();
                break;
            }
        if (*edges != 0) fc.cone_edges = *edges;
        if (fc.cone_edges < 16)
            throw InputError("--cone-edges", "= " + std::to_string(fc.cone_edges) +
                                                 " must be >= 16 (edges of the inscribed cones)");
        if (params.contains("half_angle_deg") && params["half_angle_deg"].is_number())
            fc.half_angle_deg = params["half_angle_deg"].get<double>();
        else if (params.contains("mu") && params["mu"].is_number())
            fc.half_angle_deg = std::atan(params["mu"].get<double>()) * 180.0 / M_PI;
        else
            throw InputError(*path, "parameters.half_angle_deg is missing");
        if (!(fc.half_angle_deg > 0.0 && fc.half_angle_deg < 90.0))
            throw InputError(*path, "parameters.half_angle_deg = " +
                                        std::to_string(fc.half_angle_deg) + " must be in (0, 90)");
        if (!doc.contains("grasps") || !doc["grasps"].is_array())
            throw InputError(*path, "\"grasps\" must be a list");
        const auto& grasps = doc["grasps"];
        // Force closure does not depend on the torque reference; it only needs a common one.
        WrenchFrame frame;
        if (doc.contains("torque_reference")) {
            const auto& t = doc["torque_reference"];
            const auto number = [](const nlohmann::json& v) { return v.is_number(); };
            if (!t.is_object() || !t.contains("center") || !t["center"].is_array() ||
                t["center"].size() != 3 ||
                !std::all_of(t["center"].begin(), t["center"].end(), number) ||
                !t.contains("length") || !t["length"].is_number())
                throw InputError(*path,
                                 "torque_reference must be {center: [x, y, z], length: > 0}");
            frame.center =
                Eigen::Vector3d(t["center"][0].get<double>(), t["center"][1].get<double>(),
                                t["center"][2].get<double>());
            frame.length = t["length"].get<double>();
            if (!frame.center.allFinite() || !std::isfinite(frame.length) || !(frame.length > 0))
                throw InputError(*path, "torque_reference must be finite with length > 0");
        }
        std::size_t passed = 0;
        std::vector<std::size_t> failed;
        for (std::size_t i = 0; i < grasps.size(); ++i) {
            const std::string where = "grasps[" + std::to_string(i) + "].";
            if (!grasps[i].contains("positions") || !grasps[i].contains("normals"))
                throw InputError(*path, where + "positions and normals are required");
            const auto x = rows4(grasps[i]["positions"], *path, where + "positions");
            const auto n = rows4(grasps[i]["normals"], *path, where + "normals");
            if (test_force_closure(x, n, frame, fc).force_closure)
                ++passed;
            else
                failed.push_back(i);
        }
        std::cout << "verified " << passed << "/" << grasps.size() << " force closure ("
                  << fc.cone_edges << "-edge inscribed cones, half angle " << fc.half_angle_deg
                  << " deg)" << std::endl;
        if (failed.empty()) return 0;
        std::cerr << "fcgrasp: error: " << *path << ": " << failed.size()
                  << " grasps fail the exact test, the first is grasps[" << failed.front() << "]"
                  << std::endl;
        return 3;
    };
}

}  // namespace fcgrasp
