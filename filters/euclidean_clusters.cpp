#include "filters/euclidean_clusters.hpp"

#include <numeric>
#include <tuple>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

/// Union-find with path halving and union by size.
class DisjointSets {
  public:
    explicit DisjointSets(std::size_t n) : parent_(n), size_(n, 1) {
        std::iota(parent_.begin(), parent_.end(), 0u);
    }
    std::uint32_t find(std::uint32_t x) {
        while (parent_[x] != x) {
            parent_[x] = parent_[parent_[x]];
            x = parent_[x];
        }
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (size_[a] < size_[b]) std::swap(a, b);
        parent_[b] = a;
        size_[a] += size_[b];
    }

  private:
    std::vector<std::uint32_t> parent_, size_;
};

}  // namespace

EuclideanClusters euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance,
                                     const char* stage) {
    const std::size_t n = points.size();
    const double tolerance_sq = tolerance * tolerance;
    // Cells of edge tolerance/sqrt(3) (shrunk by a relative 1e-6 against rounding in floor):
    // any two points of one cell are closer than the tolerance, so each cell is connected and
    // the components follow from a union-find over cells, linking two cells when one pair of
    // their points is within the tolerance. Linked cells differ by at most 2 along each axis.
    const double cell_size = tolerance / std::sqrt(3.0) * (1.0 - 1e-6);
    CellIndex cells(n / 4);
    std::vector<std::uint32_t> cell_of_point(n);
    for (std::size_t j = 0; j < n; ++j) {
        CellKey key;
        if (!cell_of(points[j], cell_size, key)) {
            throw InputError(stage, "tolerance = " + number_text(tolerance) +
                                        " is too small for point " + vector_text(points[j]) +
                                        "; the grid index exceeds 2^62");
        }
        cell_of_point[j] = cells.insert(key);
    }
    const std::size_t num_cells = cells.keys().size();
    // The points of each cell, contiguous (counting sort by cell).
    std::vector<std::uint32_t> cell_begin(num_cells + 1, 0);
    for (const std::uint32_t c : cell_of_point) ++cell_begin[c + 1];
    std::partial_sum(cell_begin.begin(), cell_begin.end(), cell_begin.begin());
    std::vector<Eigen::Vector3d> cell_points(n);
    {
        std::vector<std::uint32_t> fill(cell_begin.begin(), cell_begin.end() - 1);
        for (std::size_t j = 0; j < n; ++j)
            cell_points[fill[cell_of_point[j]]++] = points[j].cast<double>();
    }
    // Half of the 5x5x5 neighbourhood, so each pair of cells is tried once.
    std::vector<CellKey> offsets;
    for (std::int64_t dz = -2; dz <= 2; ++dz)
        for (std::int64_t dy = -2; dy <= 2; ++dy)
            for (std::int64_t dx = -2; dx <= 2; ++dx)
                if (std::make_tuple(dz, dy, dx) > std::make_tuple(0, 0, 0))
                    offsets.push_back({dx, dy, dz});
    DisjointSets sets(num_cells);
    for (std::uint32_t c = 0; c < num_cells; ++c) {
        const CellKey& key = cells.keys()[c];
        for (const CellKey& d : offsets) {
            const std::uint32_t other = cells.find({key[0] + d[0], key[1] + d[1], key[2] + d[2]});
            if (other == CellIndex::kNone || sets.find(c) == sets.find(other)) continue;
            bool linked = false;
            for (std::uint32_t a = cell_begin[c]; a < cell_begin[c + 1] && !linked; ++a) {
                for (std::uint32_t b = cell_begin[other]; b < cell_begin[other + 1]; ++b) {
                    if ((cell_points[a] - cell_points[b]).squaredNorm() <= tolerance_sq) {
                        linked = true;
                        break;
                    }
                }
            }
            if (linked) sets.unite(c, other);
        }
    }
    // Clusters numbered by their lowest point index.
    EuclideanClusters out;
    out.cluster_of_point.resize(n);
    std::vector<std::uint32_t> cluster_of_root(num_cells, CellIndex::kNone);
    for (std::size_t j = 0; j < n; ++j) {
        std::uint32_t& cluster = cluster_of_root[sets.find(cell_of_point[j])];
        if (cluster == CellIndex::kNone) {
            cluster = static_cast<std::uint32_t>(out.sizes.size());
            out.sizes.push_back(0);
        }
        out.cluster_of_point[j] = cluster;
        ++out.sizes[cluster];
    }
    return out;
}

}  // namespace fcgrasp
