#include "grasp/refine.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "grasp/error.hpp"
#include "grasp/quality.hpp"

namespace fcgrasp {

void RefineParams::validate() const {
    if (seeds < 1)
        throw InputError("grasp.refine_seeds", "= " + std::to_string(seeds) + " must be >= 1");
    if (neighbors < 1 || neighbors > 64)
        throw InputError("grasp.refine_neighbors",
                         "= " + std::to_string(neighbors) + " must be in 1..64");
    if (rounds < 1)
        throw InputError("grasp.refine_rounds", "= " + std::to_string(rounds) + " must be >= 1");
    if (!(random_tests_per_point >= 0.0 && random_tests_per_point <= 1e6))
        throw InputError("grasp.refine_random_tests_per_point",
                         "= " + std::to_string(random_tests_per_point) + " must be in [0, 1e6]");
}

std::vector<std::vector<std::uint32_t>> nearest_neighbors(const SurfacePoints& points, int k) {
    const std::size_t n = points.size();
    std::vector<std::vector<std::uint32_t>> out(n);
    if (n < 2 || k < 1) return out;
    Eigen::Vector3d lo = points.positions[0], hi = lo;
    for (const auto& p : points.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    // About two points a cell on a surface: side ~ the mean spacing.
    const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-12);
    const double side = std::max(
        std::sqrt(extent.x() * extent.y() + extent.y() * extent.z() + extent.z() * extent.x()) /
            std::sqrt(static_cast<double>(n) / 2.0),
        1e-12);
    const auto cell_of = [&](const Eigen::Vector3d& p) {
        return std::array<std::int64_t, 3>{
            static_cast<std::int64_t>(std::floor((p.x() - lo.x()) / side)),
            static_cast<std::int64_t>(std::floor((p.y() - lo.y()) / side)),
            static_cast<std::int64_t>(std::floor((p.z() - lo.z()) / side))};
    };
    const auto key = [](const std::array<std::int64_t, 3>& c) {
        return (static_cast<std::uint64_t>(c[0]) << 42) ^ (static_cast<std::uint64_t>(c[1]) << 21) ^
               static_cast<std::uint64_t>(c[2]);
    };
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
    for (std::size_t i = 0; i < n; ++i) grid[key(cell_of(points.positions[i]))].push_back(i);
    const std::size_t want = std::min<std::size_t>(k, n - 1);
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
        const Eigen::Vector3d& p = points.positions[i];
        const auto c = cell_of(p);
        std::vector<std::pair<double, std::uint32_t>> found;
        // Grow the cube of cells until the k-th nearest found is closer than the unsearched shell.
        for (std::int64_t r = 0;; ++r) {
            for (std::int64_t a = -r; a <= r; ++a)
                for (std::int64_t b = -r; b <= r; ++b)
                    for (std::int64_t d = -r; d <= r; ++d) {
                        if (std::max({std::abs(a), std::abs(b), std::abs(d)}) != r) continue;
                        const auto it = grid.find(key({c[0] + a, c[1] + b, c[2] + d}));
                        if (it == grid.end()) continue;
                        for (const std::uint32_t j : it->second)
                            if (j != i)
                                found.emplace_back((points.positions[j] - p).squaredNorm(), j);
                    }
            if (found.size() >= want) {
                std::sort(found.begin(), found.end());
                const double reach = r * side;  // every unsearched point is farther than this
                if (found[want - 1].first <= reach * reach || found.size() == n - 1) break;
            }
            if (found.size() == n - 1) {
                std::sort(found.begin(), found.end());
                break;
            }
        }
        out[i].reserve(want);
        for (std::size_t q = 0; q < want; ++q) out[i].push_back(found[q].second);
    });
    return out;
}

std::vector<RefinedGrasp> refine_grasps(const SurfacePoints& points, const WrenchFrame& frame,
                                        const std::vector<ContactIndices>& seeds,
                                        const std::vector<double>& seed_epsilon,
                                        const RefineParams& params, double half_angle_deg,
                                        int cone_edges, int threads,
                                        const std::function<bool(const ContactIndices&)>& allowed,
                                        const std::function<bool()>& stop, RefineStats* stats) {
    params.validate();
    const auto start = std::chrono::steady_clock::now();
    std::vector<RefinedGrasp> out;
    if (seeds.empty()) return out;
    ForceClosureParams fc;
    fc.half_angle_deg = half_angle_deg;
    fc.cone_edges = cone_edges;
    QualityParams qp;
    qp.half_angle_deg = half_angle_deg;
    qp.cone_edges = cone_edges;
    const auto neighbors = nearest_neighbors(points, params.neighbors);
    const auto gather = [&](const std::vector<Eigen::Vector3d>& v, const ContactIndices& q) {
        return std::array<Eigen::Vector3d, 4>{v[q[0]], v[q[1]], v[q[2]], v[q[3]]};
    };
    std::vector<RefinedGrasp> result(seeds.size());
    std::vector<std::uint64_t> tested(seeds.size(), 0);
    std::vector<char> improved(seeds.size(), 0);
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(std::size_t{0}, seeds.size(), [&](std::size_t s) {
            ContactIndices current = seeds[s];
            double best = seed_epsilon[s];
            for (int round = 0; round < params.rounds; ++round) {
                if (stop && stop()) break;
                ContactIndices move = current;
                double move_eps = best;
                for (int f = 0; f < 4; ++f) {
                    for (const std::uint32_t q : neighbors[current[f]]) {
                        if (std::find(current.begin(), current.end(), q) != current.end()) continue;
                        ContactIndices cand = current;
                        cand[f] = q;
                        std::sort(cand.begin(), cand.end());
                        if (!allowed(cand)) continue;
                        const auto x = gather(points.positions, cand);
                        const auto n = gather(points.normals, cand);
                        // The cheap bound rules out most moves before the exact test.
                        if (epsilon_upper_bound(x, n, frame, qp) <= move_eps) continue;
                        ++tested[s];
                        if (!test_force_closure(x, n, frame, fc).force_closure) continue;
                        const double e = ferrari_canny_epsilon(x, n, frame, qp);
                        if (e > move_eps || (e == move_eps && e > best && cand < move)) {
                            move = cand;
                            move_eps = e;
                        }
                    }
                }
                if (!(move_eps > best)) break;
                current = move;
                best = move_eps;
                improved[s] = 1;
            }
            result[s] = {current, best, s};
        });
    });
    for (std::size_t s = 0; s < seeds.size(); ++s) {
        if (stats) stats->moves_tested += tested[s];
        if (!improved[s]) continue;
        if (stats) ++stats->improved;
        out.push_back(result[s]);
    }
    if (stats) {
        stats->seeds += seeds.size();
        stats->refine_s +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return out;
}

}  // namespace fcgrasp
