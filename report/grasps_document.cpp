#include "report/grasps_document.hpp"

#include <algorithm>
#include <cmath>

#include "grasp/error.hpp"
#include "report/text.hpp"

namespace fcgrasp {
namespace {

using nlohmann::json;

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
    return "(" + format_fixed(v.x(), 6) + ", " + format_fixed(v.y(), 6) + ", " +
           format_fixed(v.z(), 6) + ")";
}

void check_half_angle(const json& doc, const std::string& subject) {
    const json* half = nullptr;
    if (doc.contains("parameters") && doc["parameters"].is_object() &&
        doc["parameters"].contains("half_angle_deg"))
        half = &doc["parameters"]["half_angle_deg"];
    if (!half || !half->is_number() || !(half->get<double>() > 0.0) ||
        !(half->get<double>() < 90.0))
        throw InputError(subject, "parameters.half_angle_deg must be a number in (0, 90)");
}

void check_grasp(const json& g, const std::string& which, const std::string& subject) {
    if (!g.is_object()) throw InputError(subject, which + " is not an object");
    for (const char* key : {"indices", "positions", "normals"})
        if (!g.contains(key) || !g[key].is_array() || g[key].size() != 4)
            throw InputError(subject, which + ": \"" + key + "\" must hold 4 entries");
    for (int k = 0; k < 4; ++k) {
        if (!g["indices"][k].is_number_integer() || g["indices"][k].get<std::int64_t>() < 0)
            throw InputError(subject, which + ": indices must be integers >= 0");
        if (!finite_vector(g["positions"][k]) || !finite_vector(g["normals"][k]))
            throw InputError(subject,
                             which + ": positions and normals must be 3 finite numbers each");
        if (to_vector(g["normals"][k]).norm() < 1e-9)
            throw InputError(subject, which + ": normal " + std::to_string(k) + " is zero");
    }
    if (!g.contains("epsilon") || !(g["epsilon"].is_number() || g["epsilon"].is_null()))
        throw InputError(subject, which + ": \"epsilon\" must be a number or null");
    if (g.contains("concurrency_point") && !g["concurrency_point"].is_null() &&
        !finite_vector(g["concurrency_point"]))
        throw InputError(subject,
                         which + ": \"concurrency_point\" must be null or 3 finite numbers");
    if (g.contains("forces") && (!g["forces"].is_array() || g["forces"].size() != 4 ||
                                 !std::all_of(g["forces"].begin(), g["forces"].end(),
                                              [](const json& f) { return finite_vector(f); })))
        throw InputError(subject, which + ": \"forces\" must hold 4 vectors of 3 finite numbers");
}

}  // namespace

void check_grasps_document(const json& doc, const std::string& subject) {
    if (!doc.is_object() || !doc.contains("format") ||
        (doc["format"] != "fcgrasp.grasps/1" && doc["format"] != "fcgrasp.grasps/2"))
        throw InputError(subject,
                         "not a fcgrasp.grasps/1 document nor /2 (no \"format\": "
                         "\"fcgrasp.grasps/1\" or \"fcgrasp.grasps/2\")");
    if (!doc.contains("grasps") || !doc["grasps"].is_array())
        throw InputError(subject, "\"grasps\" must be an array");
    const json& grasps = doc["grasps"];
    if (!grasps.empty()) check_half_angle(doc, subject);
    for (std::size_t i = 0; i < grasps.size(); ++i)
        check_grasp(grasps[i], "grasp " + std::to_string(i), subject);
}

void check_grasps_points(const json& doc, const std::vector<Eigen::Vector3d>& positions,
                         const std::string& subject) {
    const json& grasps = doc["grasps"];
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const json& g = grasps[i];
        const std::string which = "grasp " + std::to_string(i);
        for (int k = 0; k < 4; ++k) {
            const std::uint64_t index = g["indices"][k].get<std::uint64_t>();
            if (index >= positions.size())
                throw InputError(
                    subject, "has " + std::to_string(positions.size()) + " points but " + which +
                                 " of the grasps document uses point " + std::to_string(index) +
                                 "; use the points the grasps were planned on");
            const Eigen::Vector3d p = to_vector(g["positions"][k]);
            if ((positions[index] - p).norm() > 1e-6)
                throw InputError(subject, "point " + std::to_string(index) + " is at " +
                                              format_vector(positions[index]) + " but contact " +
                                              std::to_string(k) + " of " + which +
                                              " of the grasps document is at " + format_vector(p) +
                                              "; use the points the grasps were planned on");
        }
    }
}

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
        if (g.contains("forces")) {
            std::array<Eigen::Vector3d, 4> f;
            for (int k = 0; k < 4; ++k) f[k] = to_vector(g["forces"][k]);
            d.forces = f;
        }
        if (g.contains("observed") && g["observed"].is_array() && g["observed"].size() == 4) {
            std::array<bool, 4> seen{};
            for (int k = 0; k < 4; ++k)
                seen[k] = !g["observed"][k].is_boolean() || g["observed"][k].get<bool>();
            d.observed = seen;
        }
        out.push_back(d);
    }
    return out;
}

}  // namespace fcgrasp
