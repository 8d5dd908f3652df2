#pragma once
/// Section III-C: all 4-subsets of a set of unit vectors that positively span R^3.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fcgrasp {

enum class EnumerationMethod {
    kRangeSearch,  ///< the paper's: (α, β) order, trihedron bounding boxes, orthogonal range search
    kDirect,       ///< every triple, then every later vector, with precomputed cross products
    kBruteForce,  ///< plain enumeration of all 4-subsets: the test oracle
};

/// "range-search", "direct" or "brute-force".
const char* to_string(EnumerationMethod method);
/// Parses the names of to_string; throws InputError("enumeration", ...) otherwise.
EnumerationMethod parse_enumeration_method(const std::string& name);

/// One positively spanning 4-set: local indices into the input, ascending, and its coefficients.
struct SpanningQuad {
    std::array<std::uint32_t, 4> local;
    Eigen::Vector4d lambda;  ///< Σ λ_i v_i = 0, λ_i > 0, Σ λ_i = 1 (from positively_spanning_4)
};

/// Reusable buffers, so the hot loop does not allocate.
struct EnumerationWorkspace {
    std::vector<double> alpha, beta, alpha_raw, beta_raw;
    std::vector<std::uint32_t> order, tree, candidates;
    std::vector<Eigen::Vector3d> sorted, cross;
    /// Polled once per pair of first indices on sets of kStopCheckSize or more vectors (an
    /// enumeration of n vectors costs O(n^4), seconds for a few hundred); when it returns true
    /// the enumeration returns at once with part of the output. Empty: never polled.
    std::function<bool()> stop;
};

/// Sets smaller than this are enumerated without polling EnumerationWorkspace::stop.
inline constexpr std::size_t kStopCheckSize = 48;

/// Appends every 4-subset of `v` (unit vectors v(s) of Section III-C) that positively spans R^3,
/// each exactly once. All methods return the same set (the order may differ); each decides a
/// 4-set with positively_spanning_4 on its vectors in ascending index order.
void find_equilibrium_grasps(const std::vector<Eigen::Vector3d>& v, EnumerationMethod method,
                             EnumerationWorkspace& workspace, std::vector<SpanningQuad>& out);

}  // namespace fcgrasp
