#pragma once
/// Rigid poses of scans and cameras: parsing from numbers, TUM trajectories and the Stanford
/// `bun.conf` registration file. A pose T maps a point p of the scan/camera frame into the world
/// frame as world = T·p = R·p + t (metres).
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace fcgrasp {

/// Builds T_world_scan from either
///  - 7 values [tx, ty, tz, qx, qy, qz, qw] (metres; Hamilton quaternion, normalised here; its
///    norm must be >= 1e-6), or
///  - 16 values, a row-major 4x4 matrix whose last row is 0 0 0 1 and whose rotation block is
///    orthonormal with determinant +1 (each to 1e-6).
/// Throws InputError(subject, ...) for another count, non-finite values, a near-zero quaternion,
/// a bad last row or a non-rotation block.
Eigen::Isometry3d parse_pose(const std::vector<double>& values, const std::string& subject);

/// One line of a TUM RGB-D trajectory.
struct TimedPose {
    double timestamp = 0.0;                                            ///< seconds
    Eigen::Isometry3d T_world_sensor = Eigen::Isometry3d::Identity();  ///< metres
};

/// Reads a TUM RGB-D trajectory: one "timestamp tx ty tz qx qy qz qw" per line (the sensor's pose
/// in the world, world = R·p + t); blank lines and lines starting with '#' are skipped. Throws
/// InputError(path, "line N: ...") for a missing file, a line without 8 numbers or a bad pose.
std::vector<TimedPose> read_tum_trajectory(const std::string& path);

/// One `bmesh` line of a bun.conf file.
struct NamedPose {
    std::string file;  ///< the scan's file name as written in the conf
    std::string path;  ///< `file` resolved against the conf's directory when relative
    Eigen::Isometry3d T_world_scan = Eigen::Isometry3d::Identity();  ///< metres
};

/// Reads a Stanford 3D Scanning Repository registration file (`bun.conf`): lines
/// "bmesh <file> tx ty tz qx qy qz qw"; the "camera ..." line (a viewing pose only) and blank
/// lines are skipped. The stored quaternions are the INVERSE rotation (world = Rᵀ·p + t with R
/// built from (qx, qy, qz, qw)), so they are conjugated here: the returned poses follow the
/// world = R·p + t convention of this header. Throws InputError(path, "line N: ...") for a missing
/// file, an unknown keyword, a line without a file and 7 numbers, or a zero quaternion.
std::vector<NamedPose> read_bunny_conf(const std::string& path);

}  // namespace fcgrasp
