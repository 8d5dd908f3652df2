#pragma once
/// Helpers shared by the filter stages: input checks, a hash grid of cells, a PCL conversion for
/// the oracle tests and a portable seeded RNG.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "filters/stage.hpp"
#include "geometry/cloud.hpp"
#include "geometry/number_text.hpp"

namespace fcgrasp {

/// Throws EmptyResultError(stage, "removed every point (N in): <hint>") when `kept` is 0.
void require_points_left(const char* stage, std::size_t kept, std::size_t in,
                         const std::string& hint);

/// The positions as PCL points (metres), same order: the stages' tests use PCL as their oracle.
pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl_xyz(const std::vector<Eigen::Vector3f>& positions);

/// The integer cell floor(p / cell_size) of the grid through the origin, per axis.
using CellKey = std::array<std::int64_t, 3>;

/// Sets `key` to the cell of `p` and returns true, or returns false when a coordinate /
/// cell_size is not below 2^62 in magnitude (or not finite). cell_size > 0.
bool cell_of(const Eigen::Vector3f& p, double cell_size, CellKey& key);

/// A hash map from cells to dense ids 0, 1, ... in first-insertion order (open addressing;
/// the grids of voxel_downsample and select_cluster).
class CellIndex {
  public:
    /// Room for about `expected` cells before the table grows.
    explicit CellIndex(std::size_t expected = 0);
    /// The id of `key`, added as the next id when new.
    std::uint32_t insert(const CellKey& key);
    /// The id of `key`, or kNone when absent.
    std::uint32_t find(const CellKey& key) const;
    /// The cells by id.
    const std::vector<CellKey>& keys() const { return keys_; }
    static constexpr std::uint32_t kNone = 0xffffffffu;

  private:
    std::size_t slot_of(const CellKey& key) const;
    void grow();
    std::vector<std::uint32_t> slots_;
    std::vector<CellKey> keys_;
    std::size_t mask_ = 0;
};

/// Cells of a grid packed into one 64-bit key, 21 bits per axis relative to a corner cell, for
/// clouds whose extent fits (2^21 cells per axis): one integer compare per probe, and the key
/// order is the (z, y, x) cell order. make() returns nothing when the extent does not fit.
class PackedGrid {
  public:
    static std::optional<PackedGrid> make(const std::vector<Eigen::Vector3f>& points,
                                          double cell_size);
    /// The packed key of `p`, one of the points make() saw.
    std::uint64_t key(const Eigen::Vector3f& p) const {
        std::uint64_t k = 0;
        for (int a = 2; a >= 0; --a) {
            const auto c = static_cast<std::int64_t>(std::floor(p[a] / cell_size_)) - corner_[a];
            k = (k << 21) | static_cast<std::uint64_t>(c);
        }
        return k;
    }

  private:
    double cell_size_ = 1.0;
    CellKey corner_{};
};

/// A hash map from 64-bit keys to dense ids 0, 1, ... in first-insertion order.
class PackedIndex {
  public:
    explicit PackedIndex(std::size_t expected = 0);
    /// The id of `key`, added as the next id when new.
    std::uint32_t insert(std::uint64_t key);
    const std::vector<std::uint64_t>& keys() const { return keys_; }

  private:
    void grow();
    std::vector<std::uint32_t> slots_;
    std::vector<std::uint64_t> keys_;
    std::size_t mask_ = 0;
};

/// A uniform integer in [0, bound) from `rng` by rejection, identical on every platform (unlike
/// std::uniform_int_distribution, whose algorithm is implementation-defined). `bound` > 0.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound);

/// "[x, y, z]" with shortest round-trip formatting, for error messages.
std::string vector_text(const Eigen::Vector3d& v);
std::string vector_text(const Eigen::Vector3f& v);

}  // namespace fcgrasp
