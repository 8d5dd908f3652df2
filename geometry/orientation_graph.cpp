#include "geometry/orientation_graph.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "geometry/knn_tree.hpp"

namespace fcgrasp {

namespace {

// A point whose edges are this strong on average (or stronger) is fully supported by its
// neighbours: on a smooth sheet sampled a few points per curvature radius the mean is over 0.8.
constexpr double kFullSupport = 2.0;
// A tree whose points' evidence is this strong on average (or stronger) is fully covered: on a
// closed scan nearly every point's rays decide (mean |e| near 1), on one open range scan most
// rays escape on both sides (mean |e| about 0.2) and its few votes are no basis for its sign.
constexpr double kFullCoverage = 2.0;

struct Edge {
    std::uint32_t a, b;
    float weight;       ///< w_ab in [0, 1]
    std::int8_t agree;  ///< c_ab: +1 when n_a·n_b >= 0, else −1
};

/// Hoppe's edge strength with the tangent-plane factor (see the header).
float edge_weight(const Eigen::Vector3f& pa, const Eigen::Vector3f& na, const Eigen::Vector3f& pb,
                  const Eigen::Vector3f& nb) {
    const Eigen::Vector3f d = pb - pa;
    const float length = d.norm();
    const float agreement = std::abs(na.dot(nb));
    if (!(length > 0.0f)) return agreement;  // coincident points: only the normals say anything
    const float off_plane = std::max(std::abs(d.dot(na)), std::abs(d.dot(nb))) / length;
    return std::max(0.0f, agreement * (1.0f - off_plane));
}

/// The undirected k-NN edges, each once (a < b), sorted by (a, b).
std::vector<Edge> knn_edges(const std::vector<Eigen::Vector3f>& positions,
                            const std::vector<Eigen::Vector3f>& normals, int k) {
    const std::size_t n = positions.size();
    const KnnTree tree(positions);
    const std::size_t wanted = std::min<std::size_t>(static_cast<std::size_t>(k) + 1, n);
    std::vector<std::uint32_t> neighbours(n * static_cast<std::size_t>(k), UINT32_MAX);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
        std::vector<float> d2;
        std::vector<std::uint32_t> found;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            tree.nearest_k(positions[i], wanted, d2, found);
            std::size_t taken = 0;
            for (const std::uint32_t j : found) {
                if (j == i || taken == static_cast<std::size_t>(k)) continue;
                neighbours[i * static_cast<std::size_t>(k) + taken++] = j;
            }
        }
    });
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    pairs.reserve(neighbours.size());
    for (std::size_t i = 0; i < n; ++i) {
        for (int t = 0; t < k; ++t) {
            const std::uint32_t j = neighbours[i * static_cast<std::size_t>(k) + t];
            if (j == UINT32_MAX) continue;
            const auto a = static_cast<std::uint32_t>(std::min<std::size_t>(i, j));
            const auto b = static_cast<std::uint32_t>(std::max<std::size_t>(i, j));
            pairs.emplace_back(a, b);
        }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<Edge> edges(pairs.size());
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, pairs.size(), 4096), [&](const auto& range) {
            for (std::size_t e = range.begin(); e != range.end(); ++e) {
                const auto [a, b] = pairs[e];
                edges[e] = {a, b, edge_weight(positions[a], normals[a], positions[b], normals[b]),
                            normals[a].dot(normals[b]) >= 0.0f ? std::int8_t{1} : std::int8_t{-1}};
            }
        });
    return edges;
}

class UnionFind {
  public:
    explicit UnionFind(std::size_t n) : parent_(n) {
        std::iota(parent_.begin(), parent_.end(), std::uint32_t{0});
    }
    std::uint32_t find(std::uint32_t x) {
        while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
        return x;
    }
    bool unite(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return false;
        if (a > b) std::swap(a, b);
        parent_[b] = a;
        return true;
    }

  private:
    std::vector<std::uint32_t> parent_;
};

}  // namespace

ForestLabelling label_forest(std::size_t n, const std::vector<ForestEdge>& edges,
                             const std::vector<double>& evidence) {
    if (evidence.size() != n)
        throw std::invalid_argument("label_forest: evidence has " +
                                    std::to_string(evidence.size()) + " entries for " +
                                    std::to_string(n) + " points");
    ForestLabelling out;
    out.sign.assign(n, 0);
    out.gap.assign(n, 0.0);
    out.tree.assign(n, 0);
    // Adjacency lists (CSR): neighbour and coupling.
    std::vector<std::uint32_t> begin(n + 1, 0);
    for (const ForestEdge& e : edges) {
        if (e.a >= n || e.b >= n || e.a == e.b)
            throw std::invalid_argument("label_forest: edge out of range or a loop");
        ++begin[e.a + 1];
        ++begin[e.b + 1];
    }
    std::partial_sum(begin.begin(), begin.end(), begin.begin());
    std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> adjacent(2 * edges.size());  // (j, e)
    for (std::uint32_t e = 0; e < edges.size(); ++e) {
        adjacent[fill[edges[e].a]++] = {edges[e].b, e};
        adjacent[fill[edges[e].b]++] = {edges[e].a, e};
    }

    // Max-sum over each tree: up[i][t] is the best of i's subtree given s_i = (t ? −1 : +1),
    // down[i][t] the best of everything else given s_i. Index 0 is +1, 1 is −1.
    std::vector<std::array<double, 2>> up(n, {0.0, 0.0}), down(n, {0.0, 0.0});
    std::vector<std::uint32_t> parent(n, UINT32_MAX), parent_edge(n, UINT32_MAX), bfs;
    std::vector<double> parent_coupling(n, 0.0);
    bfs.reserve(n);
    std::vector<char> seen(n, 0);
    // The best of a subtree m seen from its parent with sign index parent_t, across coupling j.
    const auto message = [](const std::array<double, 2>& m, double j, int parent_t) {
        const double sp = parent_t ? -1.0 : 1.0;
        return std::max(m[0] + j * sp, m[1] - j * sp);
    };
    for (std::uint32_t root = 0; root < n; ++root) {
        if (seen[root]) continue;
        const std::size_t first = bfs.size();
        seen[root] = 1;
        bfs.push_back(root);
        double scale = 0.0;  // the size of the tree's objective, for ties
        for (std::size_t q = first; q < bfs.size(); ++q) {
            const std::uint32_t i = bfs[q];
            out.tree[i] = static_cast<std::uint32_t>(out.trees);
            scale += std::abs(evidence[i]);
            for (std::uint32_t a = begin[i]; a < begin[i + 1]; ++a) {
                const auto [j, e] = adjacent[a];
                if (e == parent_edge[i]) continue;  // back to the parent
                if (seen[j]) throw std::invalid_argument("label_forest: the edges have a cycle");
                seen[j] = 1;
                parent[j] = i;
                parent_edge[j] = e;
                parent_coupling[j] = edges[e].coupling;
                scale += std::abs(edges[e].coupling);
                bfs.push_back(j);
            }
        }
        for (std::size_t q = bfs.size(); q-- > first;) {
            const std::uint32_t i = bfs[q];
            up[i][0] += evidence[i];
            up[i][1] -= evidence[i];
            if (parent[i] != UINT32_MAX) {
                const double j = parent_coupling[i];
                up[parent[i]][0] += message(up[i], j, 0);
                up[parent[i]][1] += message(up[i], j, 1);
            }
        }
        for (std::size_t q = first + 1; q < bfs.size(); ++q) {
            const std::uint32_t i = bfs[q], p = parent[i];
            const double j = parent_coupling[i];
            // The parent's best without i's subtree, for each parent sign.
            const std::array<double, 2> rest = {up[p][0] - message(up[i], j, 0) + down[p][0],
                                                up[p][1] - message(up[i], j, 1) + down[p][1]};
            down[i][0] = std::max(rest[0] + j, rest[1] - j);
            down[i][1] = std::max(rest[0] - j, rest[1] + j);
        }
        // Signs and max-marginal gaps; a gap within rounding of the tree's objective is a tie.
        const double tie = 1e-12 * (scale + 1.0);
        for (std::size_t q = first; q < bfs.size(); ++q) {
            const std::uint32_t i = bfs[q];
            const double plus = up[i][0] + down[i][0], minus = up[i][1] + down[i][1];
            if (std::abs(plus - minus) <= tie) continue;
            out.sign[i] = plus > minus ? 1 : -1;
            out.gap[i] = std::abs(plus - minus);
        }
        ++out.trees;
    }
    return out;
}

OrientationGraphResult orient_by_graph(const std::vector<Eigen::Vector3f>& positions,
                                       const std::vector<Eigen::Vector3f>& normals,
                                       const std::vector<float>& evidence,
                                       const OrientationGraphParams& params) {
    const std::size_t n = positions.size();
    if (normals.size() != n || evidence.size() != n)
        throw std::invalid_argument(
            "orient_by_graph: positions, normals and evidence differ in size");
    if (params.k < 1) throw std::invalid_argument("orient_by_graph: k must be >= 1");
    OrientationGraphResult result;
    result.sign.assign(n, 0);
    result.confidence.assign(n, 0.0f);
    if (n == 0) return result;

    const std::vector<Edge> edges = knn_edges(positions, normals, params.k);

    // Maximum spanning forest by weight (Kruskal), ties by the edge order: deterministic.
    std::vector<std::uint32_t> order(edges.size());
    std::iota(order.begin(), order.end(), std::uint32_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
        return edges[x].weight > edges[y].weight;
    });
    UnionFind components(n);
    std::vector<std::uint32_t> tree_edges;
    tree_edges.reserve(n);
    for (const std::uint32_t e : order)
        if (components.unite(edges[e].a, edges[e].b)) tree_edges.push_back(e);

    // β, or for kConsistent a coupling no evidence can outweigh.
    double total_evidence = 0.0;
    for (const float e : evidence) total_evidence += std::abs(static_cast<double>(e));
    const bool consistent = params.smoothness == OrientationGraphParams::kConsistent;
    const double beta = consistent ? 4.0 * total_evidence + 1.0 : params.smoothness;
    std::vector<ForestEdge> forest;
    forest.reserve(tree_edges.size());
    for (const std::uint32_t e : tree_edges)
        forest.push_back(
            {edges[e].a, edges[e].b, beta * static_cast<double>(edges[e].weight) * edges[e].agree});
    const std::vector<double> unary(evidence.begin(), evidence.end());
    const ForestLabelling labelling = label_forest(n, forest, unary);
    result.sign = labelling.sign;
    result.trees = labelling.trees;
    // How densely the evidence covers each tree: the mean |e| over its points (0: none at all).
    std::vector<double> tree_evidence(labelling.trees, 0.0), tree_points(labelling.trees, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
        tree_evidence[labelling.tree[i]] += std::abs(static_cast<double>(evidence[i]));
        tree_points[labelling.tree[i]] += 1.0;
    }
    for (std::size_t t = 0; t < labelling.trees; ++t)
        result.trees_without_evidence += tree_evidence[t] > 0.0 ? 0 : 1;
    for (const ForestEdge& edge : forest) {
        if (result.sign[edge.a] != 0 && result.sign[edge.b] != 0 && edge.coupling != 0.0 &&
            edge.coupling * result.sign[edge.a] * result.sign[edge.b] < 0.0)
            ++result.broken_edges;
    }
    const std::vector<double>& gap = labelling.gap;

    // Agreement with every graph neighbour, weighted by the edge strength.
    std::vector<double> agree(n, 0.0), linked(n, 0.0);
    std::vector<std::uint32_t> incident(n, 0);
    for (const Edge& edge : edges) {
        ++incident[edge.a];
        ++incident[edge.b];
        if (result.sign[edge.a] == 0 || result.sign[edge.b] == 0 || !(edge.weight > 0.0f)) continue;
        const double v = static_cast<double>(edge.weight) *
                         (edge.agree * result.sign[edge.a] * result.sign[edge.b]);
        agree[edge.a] += v;
        agree[edge.b] += v;
        linked[edge.a] += edge.weight;
        linked[edge.b] += edge.weight;
    }
    for (std::size_t i = 0; i < n; ++i) {
        if (result.sign[i] == 0 || !(linked[i] > 0.0)) continue;
        const std::uint32_t t = labelling.tree[i];
        const double share = std::clamp(agree[i] / linked[i], 0.0, 1.0);
        const double support = std::min(1.0, kFullSupport * linked[i] / incident[i]);
        const double coverage = std::min(1.0, kFullCoverage * tree_evidence[t] / tree_points[t]);
        result.confidence[i] =
            static_cast<float>(std::tanh(0.5 * gap[i]) * share * support * coverage);
    }
    return result;
}

}  // namespace fcgrasp
