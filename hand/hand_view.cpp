#include "hand/hand_view.hpp"

#include <fstream>
#include <sstream>

namespace fcgrasp::hand {
namespace {

nlohmann::json column_major(const Eigen::Isometry3d& t) {
    nlohmann::json a = nlohmann::json::array();
    const Eigen::Matrix4d m = t.matrix();
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) a.push_back(m(r, c));
    return a;
}

std::string base64(const std::string& bytes) {
    static const char* kAlphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const auto a = static_cast<unsigned char>(bytes[i]),
                   b = static_cast<unsigned char>(bytes[i + 1]),
                   c = static_cast<unsigned char>(bytes[i + 2]);
        out += kAlphabet[a >> 2];
        out += kAlphabet[((a & 3) << 4) | (b >> 4)];
        out += kAlphabet[((b & 15) << 2) | (c >> 6)];
        out += kAlphabet[c & 63];
    }
    if (i + 1 == bytes.size()) {
        const auto a = static_cast<unsigned char>(bytes[i]);
        out += kAlphabet[a >> 2];
        out += kAlphabet[(a & 3) << 4];
        out += "==";
    } else if (i + 2 == bytes.size()) {
        const auto a = static_cast<unsigned char>(bytes[i]),
                   b = static_cast<unsigned char>(bytes[i + 1]);
        out += kAlphabet[a >> 2];
        out += kAlphabet[((a & 3) << 4) | (b >> 4)];
        out += kAlphabet[(b & 15) << 2];
        out += '=';
    }
    return out;
}

}  // namespace

Eigen::Isometry3d pose_from_array(const std::array<double, 7>& p) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = Eigen::Quaterniond(p[6], p[3], p[4], p[5]).normalized().toRotationMatrix();
    t.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    return t;
}

nlohmann::json viewer_hand(const HandModel& model, const nlohmann::json& document) {
    using nlohmann::json;
    json links = json::array();
    for (const Link& l : model.links()) {
        json boxes = json::array(), spheres = json::array();
        for (const CollisionShape& s : l.collision) {
            if (s.kind == CollisionShape::kBox)
                boxes.push_back({{"size", {s.size.x(), s.size.y(), s.size.z()}},
                                 {"origin", column_major(s.origin)}});
            else
                spheres.push_back({{"radius", s.radius}, {"origin", column_major(s.origin)}});
        }
        json mesh;  // null unless an STL file is readable
        if (!l.mesh.empty()) {
            std::ifstream in(l.mesh, std::ios::binary);
            std::ostringstream bytes;
            if (in) bytes << in.rdbuf();
            if (in && !bytes.str().empty()) mesh = base64(bytes.str());
        }
        Eigen::Isometry3d visual = l.visual_origin;
        visual.linear() = visual.linear() * l.mesh_scale.asDiagonal();
        links.push_back({{"name", l.name},
                         {"mesh_stl_base64", mesh},
                         {"visual_origin", column_major(visual)},
                         {"boxes", boxes},
                         {"spheres", spheres}});
    }
    json poses = json::array();
    if (document.contains("grasps"))
        for (const json& g : document["grasps"]) {
            if (!g.contains("hand") || !g["hand"].contains("joints") ||
                !g["hand"]["joints"].is_array() ||
                static_cast<int>(g["hand"]["joints"].size()) != model.dof()) {
                poses.push_back(nullptr);
                continue;
            }
            std::array<double, 7> p{};
            for (std::size_t i = 0; i < 7; ++i) p[i] = g["hand"]["palm_pose"][i].get<double>();
            Eigen::VectorXd q(model.dof());
            for (int j = 0; j < model.dof(); ++j)
                q[j] = g["hand"]["joints"][static_cast<std::size_t>(j)].get<double>();
            json per_link = json::array();
            for (const Eigen::Isometry3d& t : model.link_poses(pose_from_array(p), q))
                per_link.push_back(column_major(t));
            poses.push_back(std::move(per_link));
        }
    return {{"name", model.name()},
            {"tip_radius", model.tip_radius()},
            {"links", links},
            {"tip_links", model.tip_links()},
            {"poses", poses}};
}

}  // namespace fcgrasp::hand
