#include "filters/sample.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

std::vector<std::uint32_t> random_sample(std::size_t n, std::size_t count, std::uint64_t seed) {
    std::vector<std::uint32_t> pool(n);
    std::iota(pool.begin(), pool.end(), 0u);
    std::mt19937_64 rng(seed);
    for (std::size_t i = 0; i < count; ++i) {
        const std::size_t j = i + static_cast<std::size_t>(uniform_below(rng, n - i));
        std::swap(pool[i], pool[j]);
    }
    pool.resize(count);
    std::sort(pool.begin(), pool.end());
    return pool;
}

std::vector<std::uint32_t> farthest_sample(const std::vector<Eigen::Vector3f>& points_f,
                                           std::size_t count) {
    const std::vector<Eigen::Vector3d> points = to_double(points_f);
    const std::size_t n = points.size();
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : points) centroid += p;
    centroid /= static_cast<double>(n);
    std::size_t next = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
        const double d = (points[i] - centroid).squaredNorm();
        if (d < best) {
            best = d;
            next = i;
        }
    }
    std::vector<std::uint32_t> chosen;
    chosen.reserve(count);
    std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
    while (chosen.size() < count) {
        chosen.push_back(static_cast<std::uint32_t>(next));
        const Eigen::Vector3d& c = points[next];
        double farthest = -1.0;
        for (std::size_t i = 0; i < n; ++i) {
            nearest[i] = std::min(nearest[i], (points[i] - c).squaredNorm());
            if (nearest[i] > farthest) {
                farthest = nearest[i];
                next = i;
            }
        }
    }
    return chosen;
}

}  // namespace

SampleMethod sample_method_from_name(const std::string& name) {
    if (name == "random") return SampleMethod::kRandom;
    if (name == "farthest") return SampleMethod::kFarthest;
    throw InputError(Sample::kName, "method = '" + name + "' must be random or farthest");
}

const char* sample_method_name(SampleMethod method) {
    return method == SampleMethod::kFarthest ? "farthest" : "random";
}

void SampleParams::validate() const {
    if (count < 1) {
        throw InputError(Sample::kName, "count = " + std::to_string(count) + " must be >= 1");
    }
    if (method != SampleMethod::kRandom && method != SampleMethod::kFarthest) {
        throw InputError(Sample::kName, "method = " + std::to_string(static_cast<int>(method)) +
                                            " must be random or farthest");
    }
}

StageContract Sample::contract() const {
    StageContract c;
    c.selects = params_.method == SampleMethod::kRandom;
    return c;
}

Sample::Sample(const Params& p) : params_(p) { params_.validate(); }

StageOutput Sample::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    std::size_t count = static_cast<std::size_t>(params_.count);
    report.add("kept_all", in.size() <= count ? 1.0 : 0.0);
    if (in.size() < count && params_.allow_fewer) count = in.size();
    if (in.size() < count) {
        throw InputError(kName, "count = " + std::to_string(count) + " but only " +
                                    std::to_string(in.size()) +
                                    " points are available; lower count");
    }
    if (params_.method == SampleMethod::kRandom)
        return StageOutput::selection(random_sample(in.size(), count, params_.seed));
    // Farthest-point order is the selection order: new data.
    return StageOutput::new_cloud(in.subset(farthest_sample(in.positions, count)));
}

}  // namespace fcgrasp
