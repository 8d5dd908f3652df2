#include "filters/select_cluster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "filters/convex_parts.hpp"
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

ClusterPick cluster_pick_from_name(const std::string& name) {
    if (name == "largest") return ClusterPick::kLargest;
    if (name == "nearest") return ClusterPick::kNearest;
    throw InputError(SelectCluster::kName, "pick = '" + name + "' must be largest or nearest");
}

const char* cluster_pick_name(ClusterPick pick) {
    return pick == ClusterPick::kNearest ? "nearest" : "largest";
}

void SelectClusterParams::validate() const {
    if (!std::isfinite(tolerance) || !(tolerance > 0.0)) {
        throw InputError(SelectCluster::kName,
                         "tolerance = " + number_text(tolerance) + " must be finite and > 0");
    }
    if (pick != ClusterPick::kLargest && pick != ClusterPick::kNearest) {
        throw InputError(SelectCluster::kName, "pick = " + std::to_string(static_cast<int>(pick)) +
                                                   " must be largest or nearest");
    }
    const Eigen::Vector3d p(point[0], point[1], point[2]);
    if (!p.allFinite()) {
        throw InputError(SelectCluster::kName, "point = " + vector_text(p) + " must be finite");
    }
    if (min_size < 1) {
        throw InputError(SelectCluster::kName,
                         "min_size = " + std::to_string(min_size) + " must be >= 1");
    }
}

StageContract SelectCluster::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

SelectCluster::SelectCluster(const Params& p) : params_(p) { params_.validate(); }

StageOutput SelectCluster::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    const std::size_t n = in.size();
    const double tolerance_sq = params_.tolerance * params_.tolerance;

    // Cells of edge tolerance/sqrt(3) (shrunk by a relative 1e-6 against rounding in floor):
    // any two points of one cell are closer than the tolerance, so each cell is connected and
    // the components follow from a union-find over cells, linking two cells when one pair of
    // their points is within the tolerance. Linked cells differ by at most 2 along each axis.
    const double cell_size = params_.tolerance / std::sqrt(3.0) * (1.0 - 1e-6);
    CellIndex cells(n / 4);
    std::vector<std::uint32_t> cell_of_point(n);
    for (std::size_t j = 0; j < n; ++j) {
        CellKey key;
        if (!cell_of(in.positions[j], cell_size, key)) {
            throw InputError(kName, "tolerance = " + number_text(params_.tolerance) +
                                        " is too small for point " + vector_text(in.positions[j]) +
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
        for (std::size_t j = 0; j < n; ++j) {
            cell_points[fill[cell_of_point[j]]++] = in.positions[j].cast<double>();
        }
    }
    // Half of the 5x5x5 neighbourhood, so each pair of cells is tried once.
    std::vector<CellKey> offsets;
    for (std::int64_t dz = -2; dz <= 2; ++dz) {
        for (std::int64_t dy = -2; dy <= 2; ++dy) {
            for (std::int64_t dx = -2; dx <= 2; ++dx) {
                if (std::make_tuple(dz, dy, dx) > std::make_tuple(0, 0, 0)) {
                    offsets.push_back({dx, dy, dz});
                }
            }
        }
    }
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

    // Clusters numbered by their lowest input index.
    std::vector<std::uint32_t> cluster_of_root(num_cells, CellIndex::kNone);
    std::vector<std::uint32_t> cluster_of_point(n);
    std::vector<std::size_t> sizes;
    std::vector<double> nearest_sq;
    const Eigen::Vector3d target(params_.point[0], params_.point[1], params_.point[2]);
    for (std::size_t j = 0; j < n; ++j) {
        std::uint32_t& cluster = cluster_of_root[sets.find(cell_of_point[j])];
        if (cluster == CellIndex::kNone) {
            cluster = static_cast<std::uint32_t>(sizes.size());
            sizes.push_back(0);
            nearest_sq.push_back(std::numeric_limits<double>::infinity());
        }
        cluster_of_point[j] = cluster;
        ++sizes[cluster];
        if (params_.pick == ClusterPick::kNearest) {
            nearest_sq[cluster] = std::min(nearest_sq[cluster],
                                           (in.positions[j].cast<double>() - target).squaredNorm());
        }
    }

    const std::size_t min_size = static_cast<std::size_t>(params_.min_size);
    std::size_t small = 0;
    std::uint32_t chosen = CellIndex::kNone;
    double best_score = -std::numeric_limits<double>::infinity();
    // In order of lowest index, so a strict '>' breaks ties by lowest index.
    for (std::uint32_t cluster = 0; cluster < sizes.size(); ++cluster) {
        if (sizes[cluster] < min_size) {
            ++small;
            continue;
        }
        const double score = params_.pick == ClusterPick::kNearest
                                 ? -nearest_sq[cluster]
                                 : static_cast<double>(sizes[cluster]);
        if (score > best_score) {
            best_score = score;
            chosen = cluster;
        }
    }
    report.add("clusters", static_cast<double>(sizes.size() - small));
    report.add("small_clusters_ignored", static_cast<double>(small));
    require_points_left(kName, chosen == CellIndex::kNone ? 0 : sizes[chosen], in.size(),
                        "no cluster has min_size = " + std::to_string(params_.min_size) +
                            " points at tolerance = " + number_text(params_.tolerance) +
                            " m; raise tolerance or lower min_size");
    std::vector<std::uint32_t> keep;
    keep.reserve(sizes[chosen]);
    for (std::size_t j = 0; j < n; ++j) {
        if (cluster_of_point[j] == chosen) keep.push_back(static_cast<std::uint32_t>(j));
    }
    report.add("kept_cluster_size", static_cast<double>(keep.size()));
    if (params_.warn_touching && keep.size() >= 100) {
        std::vector<Eigen::Vector3f> kept;
        kept.reserve(keep.size());
        for (const std::uint32_t j : keep) kept.push_back(in.positions[j]);
        const Eigen::Vector3d viewpoint =
            in.has_sensors() ? in.sensors.front().origin() : Eigen::Vector3d::Zero();
        std::vector<double> large;
        for (const double share : convex_part_shares(kept, viewpoint))
            if (share >= kTouchingShare) large.push_back(share);
        report.add("convex_parts", static_cast<double>(large.size()));
        if (large.size() >= 2) {
            std::string listed;
            for (const double share : large)
                listed += (listed.empty() ? "" : ", ") +
                          std::to_string(static_cast<int>(std::lround(100.0 * share))) + "%";
            report.note("warning",
                        "the kept cluster (" + std::to_string(keep.size()) +
                            " points) falls apart into " + std::to_string(large.size()) +
                            " large locally convex parts (" + listed +
                            " of its surface) joined at concave creases: it may be several objects "
                            "touching; isolate one (crop_box, or pick: nearest with a point "
                            "on it, or a smaller tolerance)");
        }
    }
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
