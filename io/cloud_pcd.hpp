#pragma once
/// Writes a pipeline Cloud as an unorganised binary PCD: x y z, normal_x normal_y normal_z when
/// present, and one float column per named field (e.g. orientation_confidence).
#include <string>

#include "geometry/cloud.hpp"

namespace fcgrasp {

/// `comment`, when not empty, is written as a `# ` line of the header (e.g. the run id). Written
/// with write_file_atomically(); throws InputError(path, ...) if the file cannot be written.
void write_cloud_pcd(const std::string& path, const Cloud& cloud, const std::string& comment = "");

}  // namespace fcgrasp
