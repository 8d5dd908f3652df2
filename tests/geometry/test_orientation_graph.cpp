// The consistency step of orient_normals: the forest labelling against brute force, and the
// graph's behaviour on surfaces with known answers (one vote fixes a sheet; a thin plate's two
// faces are not tied together; a piece without evidence stays undecided; a contradicted point
// loses its confidence).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "geometry/orientation_graph.hpp"

namespace fcgrasp {
namespace {

double objective(const std::vector<ForestEdge>& edges, const std::vector<double>& evidence,
                 const std::vector<int>& s) {
    double v = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) v += evidence[i] * s[i];
    for (const ForestEdge& e : edges) v += e.coupling * s[e.a] * s[e.b];
    return v;
}

// Random forests of up to 12 points: the labelling's signs reach the brute-force maximum, and
// each point's gap is the maximum minus the best labelling with that point's other sign.
TEST(LabelForest, MatchesBruteForceOnRandomForests) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (int trial = 0; trial < 300; ++trial) {
        const std::size_t n = 1 + rng() % 12;
        std::vector<ForestEdge> edges;
        for (std::uint32_t i = 1; i < n; ++i) {
            if (rng() % 5 == 0) continue;  // a forest, not always a tree
            const auto parent = static_cast<std::uint32_t>(rng() % i);
            edges.push_back({parent, i, 3.0 * unit(rng)});
        }
        std::vector<double> evidence(n);
        for (double& e : evidence) e = rng() % 4 == 0 ? 0.0 : unit(rng);
        const ForestLabelling got = label_forest(n, edges, evidence);

        double best = -std::numeric_limits<double>::infinity();
        std::vector<std::array<double, 2>> best_with(n, {-std::numeric_limits<double>::infinity(),
                                                         -std::numeric_limits<double>::infinity()});
        std::vector<int> s(n);
        for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
            for (std::size_t i = 0; i < n; ++i) s[i] = (mask >> i) & 1 ? -1 : 1;
            const double v = objective(edges, evidence, s);
            best = std::max(best, v);
            for (std::size_t i = 0; i < n; ++i) {
                double& slot = best_with[i][s[i] > 0 ? 0 : 1];
                slot = std::max(slot, v);
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            const double gap = std::abs(best_with[i][0] - best_with[i][1]);
            EXPECT_NEAR(got.gap[i], gap, 1e-9) << "trial " << trial << " point " << i;
            if (gap > 1e-9) {
                EXPECT_EQ(got.sign[i], best_with[i][0] > best_with[i][1] ? 1 : -1)
                    << "trial " << trial << " point " << i;
            } else {
                EXPECT_EQ(got.sign[i], 0) << "trial " << trial << " point " << i;
            }
        }
        std::vector<int> chosen(n);
        bool decided = true;
        for (std::size_t i = 0; i < n; ++i) {
            chosen[i] = got.sign[i];
            decided &= got.sign[i] != 0;
        }
        if (decided) {
            EXPECT_NEAR(objective(edges, evidence, chosen), best, 1e-9);
        }
    }
}

TEST(LabelForest, RejectsCyclesLoopsAndBadIndices) {
    const std::vector<double> evidence(3, 0.5);
    EXPECT_THROW(label_forest(3, {{0, 1, 1.0}, {1, 2, 1.0}, {2, 0, 1.0}}, evidence),
                 std::invalid_argument);
    EXPECT_THROW(label_forest(3, {{0, 1, 1.0}, {0, 1, 1.0}}, evidence), std::invalid_argument);
    EXPECT_THROW(label_forest(3, {{1, 1, 1.0}}, evidence), std::invalid_argument);
    EXPECT_THROW(label_forest(3, {{0, 3, 1.0}}, evidence), std::invalid_argument);
    EXPECT_THROW(label_forest(2, {}, evidence), std::invalid_argument);
}

struct Sheet {
    std::vector<Eigen::Vector3f> positions, normals;
    std::vector<int> truth;  ///< +1 where the given normal is the inward one
};

// A z = height grid of points 1 mm apart whose inward normal is +z·side, given with random signs.
void add_grid(Sheet& s, float height, float side, int size, std::mt19937_64& rng) {
    for (int x = 0; x < size; ++x)
        for (int y = 0; y < size; ++y) {
            const float sign = rng() % 2 ? 1.0f : -1.0f;
            s.positions.emplace_back(0.001f * x, 0.001f * y, height);
            s.normals.emplace_back(0.0f, 0.0f, sign * side);
            s.truth.push_back(sign > 0 ? 1 : -1);
        }
}

TEST(OrientByGraph, OneVoteFixesAWholeSmoothSheet) {
    std::mt19937_64 rng(1);
    Sheet s;
    add_grid(s, 0.0f, 1.0f, 20, rng);
    std::vector<float> evidence(s.positions.size(), 0.0f);
    evidence[57] = 0.2f * s.truth[57];  // one weak vote, right
    for (const double smoothness : {8.0, OrientationGraphParams::kConsistent}) {
        OrientationGraphParams params;
        params.smoothness = smoothness;
        const OrientationGraphResult r = orient_by_graph(s.positions, s.normals, evidence, params);
        EXPECT_EQ(r.trees, 1u);
        EXPECT_EQ(r.trees_without_evidence, 0u);
        EXPECT_EQ(r.broken_edges, 0u);
        for (std::size_t i = 0; i < s.positions.size(); ++i) {
            ASSERT_EQ(r.sign[i], s.truth[i]) << i;
            // Right, but one weak vote among 400 points is no basis for trusting it.
            EXPECT_GE(r.confidence[i], 0.0f);
            EXPECT_LT(r.confidence[i], 0.01f);
        }
    }
}

TEST(OrientByGraph, WrongVotesAreOverruledByTheirRegion) {
    std::mt19937_64 rng(2);
    Sheet s;
    add_grid(s, 0.0f, 1.0f, 20, rng);
    std::vector<float> evidence(s.positions.size());
    for (std::size_t i = 0; i < evidence.size(); ++i) {
        // 15% of the votes wrong and full strength, the rest right and weak.
        evidence[i] = rng() % 100 < 15 ? -1.0f * s.truth[i] : 0.5f * s.truth[i];
    }
    const OrientationGraphResult r =
        orient_by_graph(s.positions, s.normals, evidence, OrientationGraphParams{});
    for (std::size_t i = 0; i < s.positions.size(); ++i) ASSERT_EQ(r.sign[i], s.truth[i]) << i;
}

// Two parallel sheets 1 mm apart (a thin plate: inward normals point at each other), each with a
// few right votes. Hoppe's graph links them across (parallel normals, close), and propagating
// through such a link would give one face the other's sign; the tangent-plane factor makes
// those links weak, so the labelling keeps each face's own votes.
TEST(OrientByGraph, ThePlatesTwoFacesKeepTheirOwnSigns) {
    std::mt19937_64 rng(3);
    Sheet s;
    add_grid(s, 0.0f, 1.0f, 12, rng);     // bottom face, inward +z
    add_grid(s, 0.001f, -1.0f, 12, rng);  // top face, inward −z
    std::vector<float> evidence(s.positions.size(), 0.0f);
    for (std::size_t i = 0; i < s.positions.size(); i += 29) evidence[i] = 1.0f * s.truth[i];
    const OrientationGraphResult r =
        orient_by_graph(s.positions, s.normals, evidence, OrientationGraphParams{});
    for (std::size_t i = 0; i < s.positions.size(); ++i) ASSERT_EQ(r.sign[i], s.truth[i]) << i;
}

TEST(OrientByGraph, APieceWithoutEvidenceIsUndecidedWithConfidenceZero) {
    std::mt19937_64 rng(4);
    Sheet s;
    add_grid(s, 0.0f, 1.0f, 8, rng);
    Sheet far;
    add_grid(far, 1.0f, 1.0f, 8, rng);  // a metre away: its own component
    const std::size_t first_far = s.positions.size();
    s.positions.insert(s.positions.end(), far.positions.begin(), far.positions.end());
    s.normals.insert(s.normals.end(), far.normals.begin(), far.normals.end());
    std::vector<float> evidence(s.positions.size(), 0.0f);
    for (std::size_t i = 0; i < first_far; ++i) evidence[i] = 0.8f * s.truth[i];
    OrientationGraphParams params;
    params.k = 8;
    const OrientationGraphResult r = orient_by_graph(s.positions, s.normals, evidence, params);
    EXPECT_EQ(r.trees, 2u);
    EXPECT_EQ(r.trees_without_evidence, 1u);
    for (std::size_t i = 0; i < s.positions.size(); ++i) {
        if (i < first_far) {
            EXPECT_EQ(r.sign[i], s.truth[i]) << i;
            EXPECT_GT(r.confidence[i], 0.5f) << i;
        } else {
            EXPECT_EQ(r.sign[i], 0) << i;
            EXPECT_EQ(r.confidence[i], 0.0f) << i;
        }
    }
}

// A point whose normal is tilted 60° from its flat neighbourhood's is barely linked, and one
// with a normal in the tangent plane not at all: both get a low confidence, the sheet a high one.
TEST(OrientByGraph, PointsTheirNeighboursDoNotVouchForGetALowConfidence) {
    std::mt19937_64 rng(6);
    Sheet s;
    add_grid(s, 0.0f, 1.0f, 15, rng);
    const std::size_t tilted = 7 * 15 + 7, tangent = 3 * 15 + 11;
    s.normals[tilted] = Eigen::Vector3f(std::sin(1.05f), 0.0f, std::cos(1.05f));
    s.normals[tangent] = Eigen::Vector3f(1.0f, 0.0f, 0.0f);
    std::vector<float> evidence(s.positions.size());
    for (std::size_t i = 0; i < evidence.size(); ++i) evidence[i] = 0.6f * s.truth[i];
    evidence[tilted] = evidence[tangent] = 0.0f;
    const OrientationGraphResult r =
        orient_by_graph(s.positions, s.normals, evidence, OrientationGraphParams{});
    EXPECT_LT(r.confidence[tangent], 0.1f);
    EXPECT_LT(r.confidence[tilted], 0.8f);
    std::size_t confident = 0;
    for (std::size_t i = 0; i < s.positions.size(); ++i)
        if (i != tilted && i != tangent) confident += r.confidence[i] > 0.9f;
    EXPECT_GE(confident, s.positions.size() - 2 - 10);
}

}  // namespace
}  // namespace fcgrasp
