// The hands shipped in data/hands/: found through FCGRASP_DATA_DIR (a relocated install or a
// test's copy), then the install prefix's share/fcgrasp/hands, then the source tree, so a build
// runs from its checkout and an installed binary from its prefix.
#include <cstdlib>
#include <filesystem>

#include "hand/hand.hpp"

#ifndef FCGRASP_HAND_SOURCE_DIR
#define FCGRASP_HAND_SOURCE_DIR ""
#endif
#ifndef FCGRASP_HAND_INSTALL_DIR
#define FCGRASP_HAND_INSTALL_DIR ""
#endif

namespace fcgrasp::hand {
namespace {

std::string hands_dir() {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (const char* env = std::getenv("FCGRASP_DATA_DIR"); env && *env)
        return (fs::path(env) / "hands").string();
    const std::string install = FCGRASP_HAND_INSTALL_DIR;
    if (!install.empty() && fs::is_directory(install, ec)) return install;
    return FCGRASP_HAND_SOURCE_DIR;
}

}  // namespace

std::optional<HandSpec> shipped_hand(const std::string& name) {
    if (name != "allegro_right") return std::nullopt;
    const std::string dir = hands_dir() + "/allegro_right";
    HandSpec s;
    s.urdf = dir + "/allegro_hand_right.urdf";
    // index, middle, ring, thumb: the URDF's fingers 0, 1, 2 and the thumb 3.
    s.tips = {"link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"};
    s.tip_radius = 0.0;  // the URDF's tip spheres (12 mm)
    // package://allegro_hand_description/meshes/X.STL → DIR/meshes/X.STL (first part stripped).
    s.package_dirs = {dir};
    s.name = "allegro_right";
    return s;
}

std::vector<std::string> shipped_hand_names() { return {"allegro_right"}; }

}  // namespace fcgrasp::hand
