#pragma once
/// `fcgrasp bench completion`: single views of objects on a table, completed by the default
/// depth pipeline, measured against their meshes (issue 10).
#include <string>
#include <vector>

namespace fcgrasp {

struct BenchCompletionOptions {
    std::vector<std::string> objects{"duck", "banana", "box", "cylinder", "bowl"};
    int views = 8;          ///< azimuths around each object, evenly spread
    double noise_mm = 0.0;  ///< Gaussian depth noise
    std::string duck = "samples/duck.ply", banana = "tests/data/ycb_banana.obj";
    /// Where each view's depth image and run outputs are kept ("" = a temporary folder, removed).
    std::string keep;
    std::string output = "BENCHMARKS.md";  ///< its `completion` section is rewritten
    /// Overrides of the default pipeline (--set): the grasp search of 1200 points has no time
    /// budget by default, and on a bowl (a concave inside: millions of grasps) it runs for
    /// minutes, so the bench bounds it.
    std::vector<std::string> overrides{"grasp.time_budget_s=5"};
};

/// Runs the table and writes it to stdout and to the section; returns the exit code.
int bench_completion(const BenchCompletionOptions& options);

}  // namespace fcgrasp
