// The hot kernels of the search and the ranking: `build/bin/bench_kernels`.
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "grasp/certificate.hpp"
#include "grasp/enumeration.hpp"
#include "grasp/force_closure.hpp"
#include "grasp/quality.hpp"
#include "grasp/search.hpp"
#include "grasp/spanning.hpp"
#include "grasp/traversal.hpp"
#include "pipeline/sources/torus.hpp"

namespace {

using namespace fcgrasp;

std::vector<Eigen::Vector3d> random_unit_vectors(int n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    std::vector<Eigen::Vector3d> v(n);
    for (auto& x : v) x = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    return v;
}

const SurfacePoints& torus() {
    static const SurfacePoints points = [] {
        TorusParams p;
        p.count = 2000;
        return sample_torus(p);
    }();
    return points;
}

void BM_TraverseLine(benchmark::State& state) {
    const SurfacePoints& pts = torus();
    const Cube cube = initial_cube(pts, 2.0);
    std::vector<std::uint32_t> cells;
    std::size_t i = 0;
    for (auto _ : state) {
        cells.clear();
        traverse_line(cube, 10, pts.positions[i], pts.normals[i], cells);
        benchmark::DoNotOptimize(cells.data());
        i = (i + 1) % pts.size();
    }
}
BENCHMARK(BM_TraverseLine);

void BM_PositivelySpans(benchmark::State& state) {
    const auto v = random_unit_vectors(static_cast<int>(state.range(0)), 3);
    for (auto _ : state) benchmark::DoNotOptimize(positively_spans(v));
}
BENCHMARK(BM_PositivelySpans)->Arg(8)->Arg(64)->Arg(512);

void BM_Enumeration(benchmark::State& state) {
    const auto v = random_unit_vectors(static_cast<int>(state.range(1)), 5);
    const auto method = static_cast<EnumerationMethod>(state.range(0));
    EnumerationWorkspace ws;
    std::vector<SpanningQuad> out;
    for (auto _ : state) {
        out.clear();
        find_equilibrium_grasps(v, method, ws, out);
        benchmark::DoNotOptimize(out.data());
    }
    state.SetLabel(to_string(method));
}
BENCHMARK(BM_Enumeration)
    ->ArgsProduct({{static_cast<int>(EnumerationMethod::kDirect),
                    static_cast<int>(EnumerationMethod::kRangeSearch),
                    static_cast<int>(EnumerationMethod::kBruteForce)},
                   {6, 12, 24, 48}});

/// One certified grasp of the torus, for the per-grasp kernels.
struct OneGrasp {
    ContactIndices indices;
    Certificate certificate;
    std::array<Eigen::Vector3d, 4> x, n;
};
const OneGrasp& one_grasp() {
    static const OneGrasp g = [] {
        SearchParams p;
        p.max_grasps = 1;
        const auto r = fc_grasp_search(torus(), p);
        OneGrasp out{r.grasps.at(0).indices, r.grasps.at(0).certificate, {}, {}};
        for (int k = 0; k < 4; ++k) {
            out.x[k] = torus().positions[out.indices[k]];
            out.n[k] = torus().normals[out.indices[k]];
        }
        return out;
    }();
    return g;
}

void BM_CheckCertificate(benchmark::State& state) {
    const OneGrasp& g = one_grasp();
    const double c = std::cos(10.0 * M_PI / 180.0);
    for (auto _ : state)
        benchmark::DoNotOptimize(check_certificate(torus(), g.indices, g.certificate, c));
}
BENCHMARK(BM_CheckCertificate);

void BM_ExactForceClosure16(benchmark::State& state) {
    const OneGrasp& g = one_grasp();
    const WrenchFrame frame = WrenchFrame::of(torus());
    ForceClosureParams p;
    for (auto _ : state) benchmark::DoNotOptimize(test_force_closure(g.x, g.n, frame, p));
}
BENCHMARK(BM_ExactForceClosure16);

/// The grasps of a real search: every 40th of the 400-point torus's (D = 4, seed 1), in the
/// search's canonical order; the ε kernels cycle through them.
struct SearchGrasps {
    WrenchFrame frame;
    std::vector<std::array<Eigen::Vector3d, 4>> x, n;
};
const SearchGrasps& search_grasps() {
    static const SearchGrasps g = [] {
        TorusParams tp;
        tp.count = 400;
        const SurfacePoints pts = sample_torus(tp);
        const auto r = fc_grasp_search(pts, SearchParams{});
        SearchGrasps out;
        out.frame = WrenchFrame::of(pts);
        for (std::size_t k = 0; k < r.grasps.size(); k += 40) {
            std::array<Eigen::Vector3d, 4> x, n;
            for (int f = 0; f < 4; ++f) {
                x[f] = pts.positions[r.grasps[k].indices[f]];
                n[f] = pts.normals[r.grasps[k].indices[f]];
            }
            out.x.push_back(x);
            out.n.push_back(n);
        }
        return out;
    }();
    return g;
}

// ε at 16 edges by the nearest-facet expansion (the default) and by qhull's full hull.
void BM_Epsilon16(benchmark::State& state) {
    const SearchGrasps& g = search_grasps();
    QualityParams p;
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(ferrari_canny_epsilon(g.x[i], g.n[i], g.frame, p));
        i = (i + 1) % g.x.size();
    }
    state.SetLabel("expansion, " + std::to_string(g.x.size()) + " grasps of a 400-point torus");
}
BENCHMARK(BM_Epsilon16);

void BM_EpsilonQhull16(benchmark::State& state) {
    const SearchGrasps& g = search_grasps();
    QualityParams p;
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(ferrari_canny_epsilon_qhull(g.x[i], g.n[i], g.frame, p));
        i = (i + 1) % g.x.size();
    }
    state.SetLabel("qhull, the same grasps");
}
BENCHMARK(BM_EpsilonQhull16);

void BM_EpsilonUpperBound(benchmark::State& state) {
    const SearchGrasps& g = search_grasps();
    QualityParams p;
    const int steps = static_cast<int>(state.range(0));
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(epsilon_upper_bound(g.x[i], g.n[i], g.frame, p, steps));
        i = (i + 1) % g.x.size();
    }
    // Tightness on these grasps: the median of bound / ε.
    std::vector<double> ratio;
    for (std::size_t k = 0; k < g.x.size(); ++k) {
        const double e = ferrari_canny_epsilon(g.x[k], g.n[k], g.frame, p);
        if (e > 0) ratio.push_back(epsilon_upper_bound(g.x[k], g.n[k], g.frame, p, steps) / e);
    }
    std::sort(ratio.begin(), ratio.end());
    char label[96];
    std::snprintf(label, sizeof(label), "%d descent steps; bound/ε median %.3f, p90 %.3f", steps,
                  ratio[ratio.size() / 2], ratio[ratio.size() * 9 / 10]);
    state.SetLabel(label);
}
BENCHMARK(BM_EpsilonUpperBound)->Arg(0)->Arg(20);

/// The 10,000-case agreement run: the expansion's ε against qhull's on force-closure 4-sets of
/// real searches (a fat and a thin torus, a nearly flat ellipsoid: nearly coplanar contacts),
/// half of them also at the half angle just above the smallest that keeps them force closure
/// (contacts at their cones' boundary). Joggled qhull results are not exact: left out, counted.
void BM_EpsilonAgreement(benchmark::State& state) {
    struct Case {
        std::array<Eigen::Vector3d, 4> x, n;
        double theta;
        WrenchFrame frame;
    };
    std::vector<Case> cases;
    const auto add_search = [&](const SurfacePoints& pts, std::size_t want) {
        const auto r = fc_grasp_search(pts, SearchParams{});
        const WrenchFrame frame = WrenchFrame::of(pts);
        const std::size_t step = std::max<std::size_t>(1, r.grasps.size() / want);
        for (std::size_t k = 0; k < r.grasps.size() && k / step < want; k += step) {
            Case c;
            for (int f = 0; f < 4; ++f) {
                c.x[f] = pts.positions[r.grasps[k].indices[f]];
                c.n[f] = pts.normals[r.grasps[k].indices[f]];
            }
            c.theta = 10.0;
            c.frame = frame;
            cases.push_back(c);
        }
    };
    TorusParams fat;
    fat.count = 400;
    add_search(sample_torus(fat), 3000);
    TorusParams thin = fat;
    thin.minor_radius_m = 0.025;
    thin.seed = 2;
    add_search(sample_torus(thin), 3000);
    {
        SurfacePoints flat;
        std::mt19937 rng(5);
        std::normal_distribution<double> g;
        const Eigen::Vector3d axes(0.1, 0.06, 0.004);
        while (flat.size() < 400) {
            const Eigen::Vector3d u = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
            const Eigen::Vector3d x = axes.cwiseProduct(u);
            flat.positions.push_back(x);
            flat.normals.push_back(-x.cwiseQuotient(axes.cwiseProduct(axes)).normalized());
        }
        add_search(flat, 2000);
    }
    // Contacts at their cones' boundary: the smallest half angle that keeps force closure, by
    // bisection, times (1 + 1e-4).
    const std::size_t plain = cases.size();
    for (std::size_t k = 0; k < plain && cases.size() < 10000; k += 3) {
        Case c = cases[k];
        ForceClosureParams fc;
        double lo = 0.5, hi = c.theta;
        fc.half_angle_deg = lo;
        if (test_force_closure(c.x, c.n, c.frame, fc).force_closure) continue;
        for (int it = 0; it < 30; ++it) {
            fc.half_angle_deg = 0.5 * (lo + hi);
            (test_force_closure(c.x, c.n, c.frame, fc).force_closure ? hi : lo) = fc.half_angle_deg;
        }
        c.theta = hi * (1.0 + 1e-4);
        cases.push_back(c);
    }
    std::vector<double> error(cases.size(), -1.0), value(cases.size(), 0.0);
    std::vector<char> joggled(cases.size(), 0), fallback(cases.size(), 0);
    for (auto _ : state) {
        tbb::parallel_for(std::size_t{0}, cases.size(), [&](std::size_t k) {
            QualityParams p;
            p.half_angle_deg = cases[k].theta;
            bool jog = false;
            const double oracle =
                ferrari_canny_epsilon_qhull(cases[k].x, cases[k].n, cases[k].frame, p, &jog);
            const EpsilonDetails fast = epsilon_details(cases[k].x, cases[k].n, cases[k].frame, p);
            joggled[k] = jog;
            fallback[k] = fast.used_qhull;
            value[k] = oracle;
            if (!jog && oracle > 0.0) error[k] = std::abs(fast.epsilon - oracle) / oracle;
        });
    }
    std::size_t compared = 0, jog = 0, fell = 0, over = 0;
    double worst = 0.0, worst_abs = 0.0, largest_over = 0.0;
    for (std::size_t k = 0; k < cases.size(); ++k) {
        jog += joggled[k];
        fell += fallback[k];
        if (error[k] < 0) continue;
        ++compared;
        worst = std::max(worst, error[k]);
        worst_abs = std::max(worst_abs, error[k] * value[k]);
        if (error[k] > 1e-9) {
            ++over;
            largest_over = std::max(largest_over, value[k]);
        }
    }
    char label[220];
    std::snprintf(label, sizeof(label),
                  "%zu cases: %zu compared, %zu above 1e-9 relative (their ε <= %.2g), worst "
                  "%.2g relative, %.2g absolute; %zu joggled (left out), %zu qhull fallbacks",
                  cases.size(), compared, over, largest_over, worst, worst_abs, jog, fell);
    state.SetLabel(label);
}
BENCHMARK(BM_EpsilonAgreement)->Iterations(1)->Repetitions(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
