#pragma once
// Tiny batch items for the `fcgrasp batch` tests: torus configs of 300 points with a small
// search (about half a second each), a manifest over them, and running build/bin/fcgrasp.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fcgrasp::test {

/// Writes DIR/items/torus_K.yaml for K = 0..n-1 (seed K+1) and DIR/manifest.txt listing them;
/// returns the manifest's path.
inline std::string write_torus_manifest(const std::filesystem::path& dir, int n) {
    std::filesystem::create_directories(dir / "items");
    std::ofstream manifest(dir / "manifest.txt");
    manifest << "# " << n << " small tori\n";
    for (int k = 0; k < n; ++k) {
        const std::string name = "torus_" + std::to_string(k) + ".yaml";
        std::ofstream(dir / "items" / name)
            << "source: { type: torus, major_radius: 0.1, minor_radius: 0.05, count: 300, "
               "seed: "
            << k + 1
            << " }\ngrasp: { half_angle_deg: 10, depth: 3, subdivision: 6, samples_per_cell: 4, "
               "output_grasps: 20 }\n";
        manifest << "items/" << name << "\n";
    }
    return (dir / "manifest.txt").string();
}

/// Runs build/bin/fcgrasp with `args` (shell words), stderr to `err`; returns the exit code.
inline int run_fcgrasp(const std::string& args, const std::filesystem::path& err) {
    const int status = std::system(
        (std::string(FCGRASP_BINARY) + " " + args + " 2>" + err.string() + " >/dev/null").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string file_text(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// A summary JSON's items by name.
inline std::map<std::string, nlohmann::json> summary_items(const std::filesystem::path& json) {
    std::map<std::string, nlohmann::json> items;
    const nlohmann::json doc = nlohmann::json::parse(file_text(json));
    for (const nlohmann::json& it : doc["items"]) items[it["name"].get<std::string>()] = it;
    return items;
}

/// The fields of a summary item that do not depend on when and how often it ran.
inline nlohmann::json result_fields(const nlohmann::json& item) {
    nlohmann::json r;
    for (const char* k : {"index", "item", "name", "status", "exit_code", "points", "grasps_found",
                          "grasps_written", "best_epsilon", "reason"})
        r[k] = item[k];
    return r;
}

}  // namespace fcgrasp::test
