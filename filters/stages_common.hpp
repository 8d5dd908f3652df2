#pragma once
/// Helpers shared by the filter stages: input checks, a hash grid of cells, a PCL conversion for
/// the oracle tests and a portable seeded RNG.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "filters/stage.hpp"
#include "geometry/cloud.hpp"
#include "geometry/number_text.hpp"

namespace fcgrasp {

/// Throws InputError(stage, "removed every point (N in): <hint>") when `kept` is 0.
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

/// A uniform integer in [0, bound) from `rng` by rejection, identical on every platform (unlike
/// std::uniform_int_distribution, whose algorithm is implementation-defined). `bound` > 0.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound);

/// "[x, y, z]" with shortest round-trip formatting, for error messages.
std::string vector_text(const Eigen::Vector3d& v);
std::string vector_text(const Eigen::Vector3f& v);

}  // namespace fcgrasp
