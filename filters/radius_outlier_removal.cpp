#include "filters/radius_outlier_removal.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "filters/stages_common.hpp"
#include "geometry/knn_tree.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void RadiusOutlierRemovalParams::validate() const {
    if (!std::isfinite(radius) || !(radius > 0.0)) {
        throw InputError(RadiusOutlierRemoval::kName,
                         "radius = " + number_text(radius) + " must be finite and > 0");
    }
    if (min_neighbors < 1) {
        throw InputError(RadiusOutlierRemoval::kName,
                         "min_neighbors = " + std::to_string(min_neighbors) + " must be >= 1");
    }
}

StageContract RadiusOutlierRemoval::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

RadiusOutlierRemoval::RadiusOutlierRemoval(const Params& p) : params_(p) { params_.validate(); }

StageOutput RadiusOutlierRemoval::compute(const Cloud& in, PipelineContext&,
                                          StageReport& report) const {
    const std::size_t n = in.size();
    const KnnTree tree(in.positions);

    // The (min_neighbors + 1)-th nearest point (the query itself is the first) decides: cheaper
    // than a radius search in dense clouds, and the same rule as PCL's dense branch.
    const std::size_t wanted = static_cast<std::size_t>(params_.min_neighbors) + 1;
    const double max_sqr = params_.radius * params_.radius;
    std::vector<char> inlier(n, 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
        std::vector<KnnTree::Neighbour> heap;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            tree.nearest(in.positions[i], wanted, heap);
            // The heap's front is the farthest of the `wanted` nearest.
            inlier[i] = heap.size() == wanted && !(max_sqr < heap.front().first);
        }
    });

    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (inlier[i]) keep.push_back(static_cast<std::uint32_t>(i));
    }
    report.add("outliers_dropped", static_cast<double>(n - keep.size()));
    require_points_left(kName, keep.size(), in.size(),
                        "no point has min_neighbors = " + std::to_string(params_.min_neighbors) +
                            " neighbours within radius = " + number_text(params_.radius) +
                            " m; raise radius or lower min_neighbors");
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
