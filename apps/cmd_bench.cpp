// fcgrasp bench paper-tables: Tables I and II of the paper, re-measured beside the paper's figures.
// fcgrasp bench pipeline CONFIG.yaml: median in-process seconds of the source and of each stage.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "apps/bench_common.hpp"
#include "apps/bench_completion.hpp"
#include "apps/commands.hpp"
#include "geometry/triangle_mesh.hpp"
#include "grasp/error.hpp"
#include "grasp/planner.hpp"
#include "io/atomic_file.hpp"
#include "io/mesh_file.hpp"
#include "pipeline/config.hpp"
#include "pipeline/runner.hpp"
#include "pipeline/source.hpp"
#include "pipeline/sources/torus.hpp"

namespace fcgrasp {
namespace {

struct PaperRow {
    int points;
    double first_s, total_s;
    int solutions;
};
// Tables I and II of Niparnan & Sudsang: averages of 20 runs on a 2.4 GHz PC.
const PaperRow kTorus[] = {{400, 0.225, 2.00, 290},
                           {800, 0.341, 7.09, 975},
                           {1200, 0.472, 14.40, 1870},
                           {1600, 0.615, 23.06, 3000},
                           {2000, 0.743, 32.82, 4322}};
const PaperRow kDuck[] = {{400, 0.261, 2.65, 145},
                          {800, 0.385, 9.46, 522},
                          {1200, 0.583, 17.79, 951},
                          {1600, 0.833, 39.65, 1450},
                          {2000, 1.146, 46.49, 1903}};

double median_epsilon(const PlanResult& r) {
    std::vector<double> e;
    for (const auto& g : r.grasps) e.push_back(g.epsilon);
    return median(e);
}

/// " --rows A B C" unless the rows are the paper's five.
std::string rows_option(const std::vector<int>& rows) {
    if (rows == std::vector<int>{400, 800, 1200, 1600, 2000}) return "";
    std::string out = " --rows";
    for (const int r : rows) out += " " + std::to_string(r);
    return out;
}

/// ε100 with the number of grasps written when fewer than 100.
std::string with_count(double eps, double written) {
    const std::string e = fmt(eps, 4);
    return written < 100 ? e + " (" + std::to_string(static_cast<long long>(written)) + ")" : e;
}

struct Options {
    std::string table, config, output = "BENCHMARKS.md", duck = "samples/duck.ply";
    int runs = 5, threads = 0;
    std::vector<int> rows{400, 800, 1200, 1600, 2000};
    std::vector<std::string> objects{"torus", "duck"};
    std::vector<std::string> overrides;
    std::string until;
    BenchCompletionOptions completion;
};

namespace fs = std::filesystem;

/// The number of stages to run: all, or up to and including `until` (a stage name or an index).
std::size_t stage_count(const PipelineConfig& config, const std::string& until) {
    if (until.empty()) return config.stages.size();
    for (std::size_t i = 0; i < config.stages.size(); ++i) {
        if (config.stages[i]->name() == until) return i + 1;
    }
    char* end = nullptr;
    const long i = std::strtol(until.c_str(), &end, 10);
    if (end != nullptr && *end == '\0' && i >= 0 &&
        static_cast<std::size_t>(i) < config.stages.size()) {
        return static_cast<std::size_t>(i) + 1;
    }
    throw InputError("--until", "'" + until + "' is neither a stage of the config nor an index");
}

std::string ms(double seconds) {
    std::ostringstream s;
    s << std::fixed << std::setprecision(seconds < 0.01 ? 2 : 1) << 1e3 * seconds;
    return s.str();
}

/// `fcgrasp bench pipeline`: runs the source and the stages `runs` times in-process (no grasp
/// search, no files) and prints the median and minimum milliseconds of each step.
int bench_pipeline(const Options& o) {
    if (o.config.empty()) throw InputError("bench pipeline", "a CONFIG.yaml argument is required");
    const PipelineConfig config = load_pipeline_config(o.config, o.overrides);
    const std::size_t stages = stage_count(config, o.until);
    const std::string load_at_start = machine();
    // rows[0] is the source, rows[1 + i] stage i; totals with and without the source.
    std::vector<std::vector<double>> rows(stages + 1);
    std::vector<double> total, total_stages;
    std::vector<std::size_t> points(stages + 1, 0);
    // Each run is the runner's own (the same source options, in-place stages and context as
    // `fcgrasp run --until STAGE --no-grasp`), writing into a scratch folder.
    const fs::path scratch =
        fs::temp_directory_path() / ("fcgrasp-bench-pipeline-" + std::to_string(::getpid()));
    RunOptions options;
    options.output_dir = (scratch / "out").string();
    options.grasp = false;
    if (stages > 0) options.until = std::to_string(stages - 1);
    options.cancel = &g_interrupted;
    struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code ec;
            fs::remove_all(dir, ec);
        }
    } cleanup{scratch};
    for (int run = 0; run < o.runs; ++run) {
        if (g_interrupted) {
            std::cerr << "fcgrasp: error: interrupted: stopped by Ctrl-C" << std::endl;
            return 130;
        }
        const RunResult r = run_pipeline(config, options);
        rows[0].push_back(r.source_seconds);
        points[0] = r.source_points;
        double stage_sum = 0.0;
        for (std::size_t i = 0; i < stages; ++i) {
            rows[i + 1].push_back(r.stages[i].seconds);
            stage_sum += r.stages[i].seconds;
            points[i + 1] = r.stages[i].points_out;
        }
        total.push_back(r.source_seconds + stage_sum);
        total_stages.push_back(stage_sum);
        std::cerr << "bench pipeline run " << run + 1 << ": " << ms(total.back()) << " ms"
                  << std::endl;
    }
    struct rusage usage {};
    ::getrusage(RUSAGE_SELF, &usage);
    std::cout << "Config: " << o.config << ", " << o.runs << " runs, in-process (no grasp search, "
              << "no files). Machine: " << load_at_start << ".\n\n"
              << "| step | points out | median (ms) | min (ms) |\n|---|---|---|---|\n";
    for (std::size_t i = 0; i <= stages; ++i) {
        const std::string name = i == 0 ? "source" : config.stages[i - 1]->name();
        std::cout << "| " << name << " | " << points[i] << " | " << ms(median(rows[i])) << " | "
                  << ms(*std::min_element(rows[i].begin(), rows[i].end())) << " |\n";
    }
    std::cout << "| total, stages only | | " << ms(median(total_stages)) << " | "
              << ms(*std::min_element(total_stages.begin(), total_stages.end())) << " |\n"
              << "| total with the source | | " << ms(median(total)) << " | "
              << ms(*std::min_element(total.begin(), total.end())) << " |\n"
              << "\nPeak memory (resident, the whole process): "
              << static_cast<double>(usage.ru_maxrss) / 1024.0 << " MB\n";
    return 0;
}

}  // namespace

Command add_bench_command(CLI::App& app) {
    auto o = std::make_shared<Options>();
    CLI::App* cmd = app.add_subcommand(
        "bench",
        "Benchmarks; `bench paper-tables` reproduces Tables I and II of the paper and "
        "rewrites its section of BENCHMARKS.md; `bench pipeline CONFIG.yaml` prints the median "
        "in-process time of the source and of each stage; `bench completion` measures single views "
        "of objects on a table, completed, against their meshes, and rewrites its section");
    cmd->add_option("table", o->table, "paper-tables | pipeline | completion")
        ->required()
        ->check(CLI::IsMember({"paper-tables", "pipeline", "completion"}));
    cmd->add_option("config", o->config, "pipeline YAML (bench pipeline)");
    cmd->add_option("--runs", o->runs,
                    "runs per row, each on a fresh sample (paper-tables); runs of the whole "
                    "pipeline (pipeline)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--set", o->overrides,
                    "KEY=VALUE config override (bench pipeline; bench completion, replacing its "
                    "grasp.time_budget_s=5)");
    cmd->add_option("--until", o->until,
                    "last stage to run, a name or an index (bench pipeline; default all)");
    cmd->add_option("--threads", o->threads, "worker threads, 0 = all cores")
        ->capture_default_str();
    cmd->add_option("--rows", o->rows, "point counts")->capture_default_str();
    cmd->add_option("--objects", o->objects,
                    "paper-tables: torus and/or duck; completion: any of duck, banana, box, "
                    "cylinder, bowl (default all five)");
    cmd->add_option("--views", o->completion.views,
                    "completion: azimuths around each object, evenly spread")
        ->capture_default_str();
    cmd->add_option("--noise-mm", o->completion.noise_mm,
                    "completion: Gaussian depth noise, millimetres")
        ->capture_default_str();
    cmd->add_option("--banana", o->completion.banana, "completion: the banana mesh (OBJ, metres)")
        ->capture_default_str();
    cmd->add_option("--keep", o->completion.keep,
                    "completion: keep each view's depth image and run outputs in this folder "
                    "(OBJECT_VIEW/depth.png, OBJECT_VIEW/out/...)");
    cmd->add_option("--duck", o->duck, "the duck mesh (PLY, millimetres)")->capture_default_str();
    cmd->add_option("--output", o->output, "Markdown file whose section is rewritten")
        ->capture_default_str();

    auto* objects = cmd->get_option("--objects");
    return [o, objects]() {
        if (o->table == "pipeline") return bench_pipeline(*o);
        if (o->table == "completion") {
            BenchCompletionOptions c = o->completion;
            if (objects->count() > 0) c.objects = o->objects;
            c.duck = o->duck;
            if (!o->overrides.empty()) c.overrides = o->overrides;
            c.output = o->output;
            return bench_completion(c);
        }
        for (const std::string& object : o->objects)
            if (object != "torus" && object != "duck")
                throw InputError("--objects", "'" + object + "': paper-tables has torus and duck");
        if (!o->config.empty()) {
            throw InputError("bench paper-tables",
                             "takes no config argument, got '" + o->config + "'");
        }
        std::ostringstream md;
        const auto now = std::time(nullptr);
        md << "Measured " << std::put_time(std::gmtime(&now), "%Y-%m-%d") << " on " << machine()
           << ", " << (o->threads > 0 ? std::to_string(o->threads) : std::string("all"))
           << " threads, Release build.\n"
           << "Command: `build/bin/fcgrasp bench paper-tables --runs " << o->runs
           << rows_option(o->rows)
           << "`. Paper's parameters (θ = 10°, D = 4, m = 10, K = 8, cube scale 2); each run "
              "draws a fresh sample (seed = run number). Figures are medians over the runs; the "
              "paper's are means of 20 runs on a 2.4 GHz PC (1 core).\n\n"
           << "- *first*: time to the first certified grasp; *to paper's count*: search time "
              "until the first N grasps of the canonical order are known (`--max-grasps N`, N = "
              "the paper's #sol); *full*: all distinct certified grasps, and the full run's time "
              "(search, certificates, the exact ranking of the 100 best with diversity, "
              "refinement); *rank* and *refine*: their parts of it; *exact*: the ranking proved "
              "its top 100 (`ranking_exact`).\n"
           << "- *random*: the baseline (`--method random --no-refine`: random 4-sets, the exact "
              "test, the same exact ranking and diversity) given the full run's time for its "
              "whole run; *random + refine*: the same with refinement. ε100: median "
              "Ferrari–Canny ε (L1, 16-edge inscribed cones) of the written top 100 (the count "
              "in brackets when fewer were written).\n\n";
        TriangleMesh duck;
        for (const std::string& object : o->objects) {
            if (object == "duck" && duck.faces.empty()) duck = load_mesh(o->duck, 0.001);
            const PaperRow* table = object == "torus" ? kTorus : kDuck;
            md << "### "
               << (object == "torus" ? "Table I: torus (R = 0.1 m, r = 0.05 m)"
                                     : "Table II: duck (LineMOD duck.ply)")
               << "\n\n"
               << "| points | paper first (s) | first (s) | paper total (s) | to paper's count "
                  "(s) | paper total / ours | paper #sol | full #grasps | full time (s) | rank "
                  "(s) | refine (s) | exact | random #grasps, same time | ε100 ours | ε100 "
                  "random | ε100 random + refine | ours / random |\n"
               << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
            for (const int n : o->rows) {
                const PaperRow* paper = nullptr;
                for (int i = 0; i < 5; ++i)
                    if (table[i].points == n) paper = &table[i];
                std::vector<double> first, to_count, full_count, full_time, random_count, eps,
                    eps_random, eps_random_refined, rank_time, refine_time, written, written_random,
                    written_random_refined;
                bool exact = true;
                for (int run = 1; run <= o->runs; ++run) {
                    SurfacePoints points;
                    if (object == "torus") {
                        TorusParams tp;
                        tp.count = n;
                        tp.seed = run;
                        points = sample_torus(tp);
                    } else {
                        MeshSampleParams mp;
                        mp.count = n;
                        mp.seed = run;
                        points = sample_mesh_surface(duck, mp);
                    }
                    PlanParams plan;
                    // The paper's search, every grasp found ("full #grasps"): no work bound and
                    // no pruning, whose skipped grasps would not be counted (README, "Bounded
                    // work"; BENCHMARKS.md has the bounded default beside it).
                    plan.search.max_sample_members = 0;
                    plan.prune = false;
                    plan.search.threads = o->threads;
                    plan.search.seed = run;
                    plan.search.cancel = &g_interrupted;
                    plan.output_grasps = 100;
                    const PlanResult full = plan_grasps(points, plan);
                    first.push_back(full.stats.first_grasp_s);
                    full_count.push_back(full.stats.num_grasps);
                    full_time.push_back(full.stats.total_s);
                    eps.push_back(median_epsilon(full));
                    written.push_back(full.grasps.size());
                    rank_time.push_back(full.stats.rank_s + full.stats.verify_s);
                    refine_time.push_back(full.stats.refine.refine_s);
                    exact = exact && full.stats.ranking_exact;
                    if (paper) {
                        SearchParams quick = plan.search;
                        quick.max_grasps = paper->solutions;
                        to_count.push_back(fc_grasp_search(points, quick).stats.search_s);
                    }
                    // The baseline: random 4-sets, the exact test, the same exact ranking and
                    // diversity, no refinement, the same total time (the budget bounds the
                    // whole run); beside it the same with refinement, the strongest simple peer.
                    PlanParams random = plan;
                    random.method = SearchMethod::kRandom;
                    random.refine.enabled = false;
                    random.search.time_budget_s = std::max(full.stats.total_s, 1e-3);
                    const PlanResult baseline = plan_grasps(points, random);
                    random_count.push_back(baseline.stats.num_grasps);
                    eps_random.push_back(median_epsilon(baseline));
                    written_random.push_back(baseline.grasps.size());
                    random.refine.enabled = true;
                    const PlanResult refined_baseline = plan_grasps(points, random);
                    eps_random_refined.push_back(median_epsilon(refined_baseline));
                    written_random_refined.push_back(refined_baseline.grasps.size());
                    if (g_interrupted) {
                        std::cerr << "fcgrasp: error: interrupted: nothing written" << std::endl;
                        return 130;
                    }
                    std::cerr << "bench " << object << " " << n << " run " << run << ": "
                              << full.stats.num_grasps << " grasps in " << full.stats.total_s
                              << " s, random " << baseline.stats.num_grasps << std::endl;
                }
                const double ours_to_count = median(to_count);
                md << "| " << n << " | " << (paper ? fmt(paper->first_s) : "-") << " | "
                   << fmt(median(first), 4) << " | " << (paper ? fmt(paper->total_s, 2) : "-")
                   << " | " << fmt(ours_to_count, 4) << " | "
                   << (paper ? fmt(paper->total_s / ours_to_count, 0) + "×" : "-") << " | "
                   << (paper ? std::to_string(paper->solutions) : "-") << " | "
                   << static_cast<long long>(median(full_count)) << " | "
                   << fmt(median(full_time), 2) << " | " << fmt(median(rank_time), 2) << " | "
                   << fmt(median(refine_time), 2) << " | " << (exact ? "yes" : "no") << " | "
                   << static_cast<long long>(median(random_count)) << " | "
                   << with_count(median(eps), median(written)) << " | "
                   << with_count(median(eps_random), median(written_random)) << " | "
                   << with_count(median(eps_random_refined), median(written_random_refined))
                   << " | " << fmt(median(eps) / median(eps_random), 2) << "× |\n";
            }
            md << "\n";
        }
        write_section(o->output, "paper-tables", md.str());
        std::cerr << "fcgrasp bench: wrote the paper-tables section of " << o->output << std::endl;
        return 0;
    };
}

}  // namespace fcgrasp
