// The hot kernels of the search and the ranking: `build/bin/bench_kernels`.
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK_MAIN();
