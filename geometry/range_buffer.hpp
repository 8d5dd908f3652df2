#pragma once
/// What one sensor saw, by direction: the nearest range measured in each bin of an
/// equirectangular grid of directions around the sensor. It tells, for any point, whether the
/// sensor saw through it (the point lies in space the sensor saw as empty), saw it, or could not
/// have seen it (behind the seen surface, or where nothing was measured): the visibility test of
/// symmetry completion (Bohg et al., "Mind the gap", ICRA 2011).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "geometry/cloud.hpp"

namespace fcgrasp {

class RangeBuffer {
  public:
    /// An empty buffer around the sensor at T_world_sensor, with square bins of `bin_deg`
    /// degrees (> 0) in azimuth about the sensor's y axis and in elevation from its x-z plane.
    RangeBuffer(const Eigen::Isometry3d& T_world_sensor, double bin_deg);

    /// Adds a measured point (world frame): its bin keeps the nearest range.
    void add(const Eigen::Vector3f& p_world);
    /// Adds every pixel of a depth image of this sensor (pinhole `intrinsics`, z in metres, 0 = no
    /// reading).
    void add_depth_image(const DepthImage& image, const Intrinsics& intrinsics);

    enum class Seen {
        kUnknown,      ///< nothing measured in its direction (outside the view, or no reading)
        kSeenThrough,  ///< nearer than the measured surface by more than the tolerance
        kOnSurface,    ///< within the tolerance of the measured surface
        kHidden,       ///< farther than the measured surface by more than the tolerance
    };
    /// How the sensor saw world point p, with `tolerance` metres (flying pixels, noise).
    Seen classify(const Eigen::Vector3f& p_world, float tolerance) const;

    /// How far p lies in front of the measured surface along its line of sight (the measured
    /// range minus p's; < 0 behind it), or NaN where nothing was measured in its direction.
    float margin(const Eigen::Vector3f& p_world) const;

  private:
    /// The bin of a direction in the sensor frame, or -1 for the zero vector.
    std::int64_t bin_of(const Eigen::Vector3f& d_sensor) const;
    Eigen::Isometry3f T_sensor_world_;
    float bins_per_rad_;
    std::int64_t columns_, rows_;
    std::vector<float> range_;  ///< per bin; +inf where nothing was measured
};

}  // namespace fcgrasp
