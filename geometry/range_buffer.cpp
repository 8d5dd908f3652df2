#include "geometry/range_buffer.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace fcgrasp {

RangeBuffer::RangeBuffer(const Eigen::Isometry3d& T_world_sensor, double bin_deg) {
    if (!(bin_deg > 0.0) || !std::isfinite(bin_deg))
        throw std::invalid_argument("RangeBuffer: bin_deg must be > 0");
    T_sensor_world_ = T_world_sensor.inverse().cast<float>();
    bins_per_rad_ = static_cast<float>(180.0 / (M_PI * bin_deg));
    columns_ = static_cast<std::int64_t>(std::ceil(2.0 * M_PI * bins_per_rad_));
    rows_ = static_cast<std::int64_t>(std::ceil(M_PI * bins_per_rad_)) + 1;
    range_.assign(static_cast<std::size_t>(columns_ * rows_),
                  std::numeric_limits<float>::infinity());
}

std::int64_t RangeBuffer::bin_of(const Eigen::Vector3f& d) const {
    const float r = d.norm();
    if (!(r > 0.0f)) return -1;
    // Azimuth about y (x right, z forward), elevation towards y: a camera's view lies far from
    // the poles (straight up and down in its image).
    const float azimuth = std::atan2(d.x(), d.z()) + static_cast<float>(M_PI);  // [0, 2π]
    const float elevation =
        std::asin(std::clamp(d.y() / r, -1.0f, 1.0f)) + static_cast<float>(M_PI / 2);  // [0, π]
    const auto c =
        std::min<std::int64_t>(static_cast<std::int64_t>(azimuth * bins_per_rad_), columns_ - 1);
    const auto w =
        std::min<std::int64_t>(static_cast<std::int64_t>(elevation * bins_per_rad_), rows_ - 1);
    return w * columns_ + c;
}

void RangeBuffer::add(const Eigen::Vector3f& p_world) {
    const Eigen::Vector3f d = T_sensor_world_ * p_world;
    const std::int64_t b = bin_of(d);
    if (b < 0) return;
    float& slot = range_[static_cast<std::size_t>(b)];
    slot = std::min(slot, d.norm());
}

void RangeBuffer::add_depth_image(const DepthImage& image, const Intrinsics& k) {
    const Eigen::Isometry3f T_world_sensor = T_sensor_world_.inverse();
    for (std::uint32_t v = 0; v < image.height; ++v) {
        for (std::uint32_t u = 0; u < image.width; ++u) {
            const float z = image.z_m[static_cast<std::size_t>(v) * image.width + u];
            if (!(z > 0.0f) || !std::isfinite(z)) continue;
            const Eigen::Vector3f p(static_cast<float>((u - k.cx) / k.fx) * z,
                                    static_cast<float>((v - k.cy) / k.fy) * z, z);
            add(T_world_sensor * p);
        }
    }
}

RangeBuffer::Seen RangeBuffer::classify(const Eigen::Vector3f& p_world, float tolerance) const {
    const Eigen::Vector3f d = T_sensor_world_ * p_world;
    const std::int64_t b = bin_of(d);
    if (b < 0) return Seen::kSeenThrough;  // at the sensor itself
    const float measured = range_[static_cast<std::size_t>(b)];
    if (!std::isfinite(measured)) return Seen::kUnknown;
    const float r = d.norm();
    if (r < measured - tolerance) return Seen::kSeenThrough;
    if (r > measured + tolerance) return Seen::kHidden;
    return Seen::kOnSurface;
}

float RangeBuffer::margin(const Eigen::Vector3f& p_world) const {
    const Eigen::Vector3f d = T_sensor_world_ * p_world;
    const std::int64_t b = bin_of(d);
    if (b < 0) return std::numeric_limits<float>::infinity();
    const float measured = range_[static_cast<std::size_t>(b)];
    if (!std::isfinite(measured)) return std::numeric_limits<float>::quiet_NaN();
    return measured - d.norm();
}

}  // namespace fcgrasp
