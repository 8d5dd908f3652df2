// fcgrasp verify GRASPS.json: re-checks every grasp of a file with the exact test.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>

#include "apps/commands.hpp"
#include "io/grasp_json.hpp"

namespace fcgrasp {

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
        const VerifyOutcome v = verify_grasps_document(read_json(*path), *path, *edges);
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
        if (failed.empty()) return 0;
        std::cerr << "fcgrasp: error: " << *path << ": " << failed.size()
                  << " grasps fail the exact test, the first is grasps[" << failed.front() << "]"
                  << std::endl;
        return 3;
    };
}

}  // namespace fcgrasp
