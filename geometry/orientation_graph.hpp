#pragma once
/// Consistent normal signs over the k-nearest-neighbour graph, decided jointly with per-point
/// evidence (ray votes, a viewpoint): the consistency step of orient_normals.
///
/// The graph is Hoppe's Riemannian graph (Hoppe et al., "Surface reconstruction from unorganized
/// points", SIGGRAPH 1992, section 3.3): an edge joins each point to its k nearest neighbours, and
/// two neighbours on one smooth sheet of surface have normals that agree up to sign, so the edge
/// says "same sign" when n_i·n_j > 0 and "opposite" otherwise. Its strength
///     w_ij = |n_i·n_j| · (1 − max(|d·n_i|, |d·n_j|) / |d|),   d = p_j − p_i,
/// is Hoppe's normal agreement times how well each point lies in the other's tangent plane, so
/// the two sides of a thin wall (close, with parallel normals, but across the normal) are barely
/// linked and the propagation does not jump from one side to the other.
///
/// Labelling: the signs s_i = ±1 maximise
///     Σ_i e_i s_i + β Σ_(i,j) w_ij c_ij s_i s_j,   c_ij = sign(n_i·n_j),
/// over the edges of the graph's maximum spanning forest by w (the edges Hoppe propagates along),
/// where e_i in [−1, 1] is point i's evidence that its given normal is inward. On a forest this
/// labelling is solved exactly, by max-sum dynamic programming (two passes over each tree), where
/// on the whole graph it is NP-hard (the couplings have both signs). So a few confident points fix
/// the sign of their whole smooth region, unreliable votes are overruled by their neighbours, and
/// a region breaks from its neighbours only where its own evidence outweighs 2β w of the edge
/// that joins it. With β = ∞ (kConsistent) no edge breaks: each tree takes the sign of its summed
/// evidence, which is Hoppe's propagation with the sign decided by the evidence.
///
/// Confidence per point, in 0..1: tanh(Δ_i / 2) · a_i · min(1, 2 w̄_i) · min(1, 2 ē_T), where Δ_i
/// is the max-marginal gap (how much the objective loses in the best labelling that gives i the
/// other sign, alone or with its region), a_i the weighted share of its graph neighbours that
/// agree minus those that disagree (clipped at 0), w̄_i the mean strength of its graph edges, and
/// ē_T the mean |e| over its tree. So a point with no evidence anywhere in its tree, a point its
/// neighbours contradict, a point barely linked to any neighbour (a stray point, a normal far off
/// its neighbours'), and every point of a piece whose evidence is sparse (one open range scan
/// without a known sensor, where most rays escape on both sides) get a low confidence.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace fcgrasp {

struct OrientationGraphParams {
    int k = 16;  ///< neighbours of each point in the graph, >= 1
    /// β: the weight of one full-strength edge against one point's full evidence (|e| = 1).
    /// kConsistent: edges never break.
    double smoothness = 8.0;
    static constexpr double kConsistent = -1.0;
};

struct OrientationGraphResult {
    /// Per point: +1 keeps the given normal, −1 flips it, 0 when nothing decides it (its tree has
    /// no evidence at all): left as given.
    std::vector<std::int8_t> sign;
    std::vector<float> confidence;  ///< per point, in 0..1
    std::size_t trees = 0;          ///< trees of the spanning forest (connected components)
    std::size_t trees_without_evidence = 0;
    std::size_t broken_edges = 0;  ///< forest edges whose coupling the labelling breaks
};

/// One edge of a forest: points a and b and the signed coupling J_ab of the objective
/// Σ_i e_i s_i + Σ_(a,b) J_ab s_a s_b (> 0: same sign preferred).
struct ForestEdge {
    std::uint32_t a = 0, b = 0;
    double coupling = 0.0;
};

struct ForestLabelling {
    /// Per point, the sign of the labelling maximising the objective; 0 where both signs reach the
    /// maximum (e.g. a tree without evidence).
    std::vector<std::int8_t> sign;
    /// Per point, the max-marginal gap: the maximum minus the best with the point's other sign.
    std::vector<double> gap;
    std::vector<std::uint32_t> tree;  ///< per point, its tree (in order of the lowest point)
    std::size_t trees = 0;
};

/// The exact maximiser of Σ_i e_i s_i + Σ_edges J_ab s_a s_b over s in {−1, +1}^n for a forest
/// (max-sum dynamic programming, two passes per tree, O(n)), with every point's max-marginal
/// gap. Throws std::invalid_argument if the edges have a cycle, a loop or an index >= n.
ForestLabelling label_forest(std::size_t n, const std::vector<ForestEdge>& edges,
                             const std::vector<double>& evidence);

/// Signs and confidences for normals `normals` (unit) at `positions`, from `evidence` (per point,
/// in [−1, 1]: > 0 says the given normal is inward; 0 none). Deterministic; parallel in the
/// neighbour search only.
OrientationGraphResult orient_by_graph(const std::vector<Eigen::Vector3f>& positions,
                                       const std::vector<Eigen::Vector3f>& normals,
                                       const std::vector<float>& evidence,
                                       const OrientationGraphParams& params);

}  // namespace fcgrasp
