#pragma once
/// The linearized friction cones shared by the exact force-closure test and the quality measure
/// (never by the search, which must stay independent of the test that checks it).
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "grasp/force_closure.hpp"
#include "grasp/numeric.hpp"

namespace fcgrasp::detail {

constexpr int kDim = 6;       ///< wrench space
constexpr int kContacts = 4;  ///< fingers

// Scratch space that lives on the stack for the default cone sizes (16 edges: ~1,400 doubles) and
// only falls back to the heap for unusually fine cones, so the hot path does not allocate.
class Scratch {
  public:
    explicit Scratch(std::size_t n) {
        if (n > inline_.size()) {
            heap_.resize(n);
            data_ = heap_.data();
        } else {
            data_ = inline_.data();
        }
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    double* data() { return data_; }

  private:
    std::array<double, 2048> inline_;
    std::vector<double> heap_;
    double* data_ = nullptr;
};

/// Shortest decimal form of a value for error messages.
std::string format_value(double value);

/// Throws InputError("half_angle_deg" | "cone_edges", ...) unless θ in (0, 90) and edges >= 3.
void validate_cones(double half_angle_deg, int cone_edges);

/// Writes the 4·edges primitive wrenches (f, (x - c) × f / L) of the INSCRIBED cones, 6
/// consecutive doubles each, edge k of contact i at index i·edges + k. The edges' tangent comes
/// from the grasp itself, so the cones are invariant under rigid motions and uniform scaling.
/// Throws InputError for a zero or non-finite normal or a frame length that is not > 0.
void build_wrenches(const std::array<Eigen::Vector3d, 4>& positions,
                    const std::array<Eigen::Vector3d, 4>& normals, const WrenchFrame& frame,
                    double half_angle_deg, int edges, double* out);

}  // namespace fcgrasp::detail
