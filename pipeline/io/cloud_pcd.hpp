#pragma once
/// Writes a pipeline Cloud as a binary PCD (x y z, plus normal_x normal_y normal_z when present),
/// keeping an organised cloud's width and height.
#include <string>

#include "filters/cloud.hpp"

namespace fcgrasp {

/// Throws InputError(path, ...) if the file cannot be written.
void write_cloud_pcd(const std::string& path, const Cloud& cloud);

}  // namespace fcgrasp
