#pragma once
/// Scan files (PCD, PLY point sets) as they are stored: points in the file's frame and units,
/// before validation, scaling and a pose (pipeline/sources/scan.hpp makes a Cloud of them).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace fcgrasp {

/// Points of a scan file, in the file's frame and units.
struct ScanFile {
    std::vector<Eigen::Vector3d> positions;  ///< may hold non-finite coordinates
    std::vector<Eigen::Vector3d> normals;    ///< empty when the file has none
    std::uint32_t width = 0, height = 1;     ///< HEIGHT > 1: organised (PCD only)
    /// The PCD's VIEWPOINT differs from PCL's default (0 0 0 1 0 0 0); always false for PLY.
    bool had_viewpoint = false;
    Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();  ///< VIEWPOINT translation, file units
};

/// What a scan file's header says.
struct ScanHeader {
    bool normals = false;    ///< all three normal fields present
    bool viewpoint = false;  ///< a PCD VIEWPOINT other than PCL's default 0 0 0 1 0 0 0
    std::uint32_t width = 0, height = 1;  ///< HEIGHT > 1: organised (PCD only)
    std::uint64_t points = 0;
};

/// Reads only the header of a `.pcd` or `.ply` scan (extension case-insensitive). Throws
/// InputError(path, ...) as read_pcd_scan / read_ply_scan do for a bad header, and for an unknown
/// extension.
ScanHeader read_scan_header(const std::string& path);

/// A PCD scan (DATA ascii, binary or binary_compressed; header and data checked before PCL reads
/// it): x y z (TYPE F, SIZE 4 or 8, COUNT 1) and normal_x normal_y normal_z when all three are
/// present. `file_size` is the file's size in bytes. Throws InputError(path, ...) for an
/// unreadable or malformed file, 0 points, missing or non-float coordinates, or a partial normal
/// triple.
ScanFile read_pcd_scan(const std::string& path, std::uint64_t file_size);

/// A PLY point set (io/ply.hpp): the vertex element's x y z and, when all three are present,
/// nx ny nz, of any scalar type; a value declared float is the float32 nearest to an ascii text.
/// The elements after the vertex element are not read (e.g. Cyberware's range_grid). Throws
/// InputError(path, ...) for a PLY with faces (or tristrips), no vertex element, 0 or more than
/// 2^32 - 1 vertices, missing coordinates, list coordinates, a partial normal triple, or
/// malformed or truncated data ("truncated: the binary data ends in vertex 7").
ScanFile read_ply_scan(const std::string& path);

}  // namespace fcgrasp
