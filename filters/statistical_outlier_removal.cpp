#include "filters/statistical_outlier_removal.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "filters/stages_common.hpp"
#include "geometry/knn_tree.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void StatisticalOutlierRemovalParams::validate() const {
    if (k < 1) {
        throw InputError(StatisticalOutlierRemoval::kName,
                         "k = " + std::to_string(k) + " must be >= 1");
    }
    if (!std::isfinite(std_mul) || std_mul < 0.0) {
        throw InputError(StatisticalOutlierRemoval::kName,
                         "std_mul = " + number_text(std_mul) + " must be finite and >= 0");
    }
}

StageContract StatisticalOutlierRemoval::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

StatisticalOutlierRemoval::StatisticalOutlierRemoval(const Params& p) : params_(p) {
    params_.validate();
}

StageOutput StatisticalOutlierRemoval::compute(const Cloud& in, PipelineContext&,
                                               StageReport& report) const {
    const std::size_t n = in.size();
    const std::size_t searcher_k = static_cast<std::size_t>(params_.k) + 1;
    // PCL reads past its neighbour list in this case; we refuse it instead.
    if (n < searcher_k) {
        throw InputError(kName, "k = " + std::to_string(params_.k) + " needs at least " +
                                    std::to_string(searcher_k) + " points, the input has " +
                                    std::to_string(n) + "; lower k");
    }
    const KnnTree tree(in.positions);

    std::vector<double> mean_distance(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const auto& range) {
        std::vector<KnnTree::Neighbour> nn;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            tree.nearest_sorted(in.positions[i], searcher_k, nn);
            double sum = 0.0;
            // Entry 0 is the query point itself (distance 0).
            for (std::size_t j = 1; j < searcher_k; ++j) sum += std::sqrt(nn[j].first);
            mean_distance[i] = sum / params_.k;
        }
    });

    double sum = 0.0, sq_sum = 0.0;
    for (const double d : mean_distance) {
        sum += d;
        sq_sum += d * d;
    }
    const double count = static_cast<double>(n);
    const double mean = sum / count;
    const double variance =
        n > 1 ? std::max(0.0, (sq_sum - sum * sum / count) / (count - 1.0)) : 0.0;
    const double threshold = mean + params_.std_mul * std::sqrt(variance);

    std::vector<std::uint32_t> keep;
    keep.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (mean_distance[i] <= threshold) keep.push_back(static_cast<std::uint32_t>(i));
    }
    report.add("outliers_dropped", static_cast<double>(n - keep.size()));
    report.add("distance_threshold", threshold);
    require_points_left(kName, keep.size(), in.size(), "raise std_mul");
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
