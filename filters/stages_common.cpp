#include "filters/stages_common.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "grasp/error.hpp"

namespace fcgrasp {

void check_stage_input(const char* stage, const Cloud& in) {
    const std::size_t n = in.size();
    if (n == 0) throw InputError(stage, "input cloud has no points; expected at least one");
    const auto check_field = [&](const std::vector<Eigen::Vector3d>& field, const char* name) {
        if (!field.empty() && field.size() != n) {
            throw InputError(stage, std::string("input has ") + std::to_string(field.size()) + " " +
                                        name + " for " + std::to_string(n) +
                                        " points; expected none or one per point");
        }
    };
    check_field(in.normals, "normals");
    check_field(in.sensor_origins, "sensor origins");
    if (in.organised() && static_cast<std::uint64_t>(in.width) * in.height != n) {
        throw InputError(stage, "organised input is " + std::to_string(in.width) + " x " +
                                    std::to_string(in.height) + " but has " + std::to_string(n) +
                                    " points; width * height must equal the point count");
    }
    if (!in.organised()) {
        for (std::size_t i = 0; i < n; ++i) {
            if (!in.positions[i].allFinite()) {
                throw InputError(stage, "point " + std::to_string(i) + " " +
                                            vector_text(in.positions[i]) +
                                            " is not finite in an unorganised cloud; only "
                                            "organised clouds may hold non-finite holes");
            }
        }
    }
}

std::vector<std::uint32_t> finite_indices(const Cloud& in) {
    std::vector<std::uint32_t> keep;
    keep.reserve(in.size());
    for (std::size_t i = 0; i < in.size(); ++i) {
        if (in.positions[i].allFinite()) keep.push_back(static_cast<std::uint32_t>(i));
    }
    return keep;
}

Cloud finite_copy(const Cloud& in, StageReport& report) {
    const std::vector<std::uint32_t> keep = finite_indices(in);
    report.add("non_finite_dropped", static_cast<double>(in.size() - keep.size()));
    return in.subset(keep);
}

void require_points_left(const char* stage, std::size_t kept, std::size_t in,
                         const std::string& hint) {
    if (kept == 0) {
        throw InputError(stage, "removed every point (" + std::to_string(in) + " in): " + hint);
    }
}

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl_xyz(const std::vector<Eigen::Vector3d>& positions) {
    auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    out->resize(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
        const Eigen::Vector3f p = positions[i].cast<float>();
        (*out)[i] = pcl::PointXYZ(p.x(), p.y(), p.z());
    }
    out->width = static_cast<std::uint32_t>(positions.size());
    out->height = 1;
    out->is_dense = true;
    return out;
}

std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound) {
    // Reject the lowest 2^64 mod bound values so every residue is equally likely.
    const std::uint64_t threshold = (0 - bound) % bound;
    for (;;) {
        const std::uint64_t r = rng();
        if (r >= threshold) return r % bound;
    }
}

std::string number_text(double value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    if (result.ec != std::errc()) return std::to_string(value);
    return std::string(buffer, result.ptr);
}

std::string vector_text(const Eigen::Vector3d& v) {
    return "[" + number_text(v.x()) + ", " + number_text(v.y()) + ", " + number_text(v.z()) + "]";
}

}  // namespace fcgrasp
