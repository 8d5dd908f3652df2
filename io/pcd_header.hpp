#pragma once
/// Our own checks of a PCD file's header and data size, run before PCL sees the file: PCL's
/// reader allocates POINTS x point size from the header alone and trusts the header's field
/// types, so a lying or malformed header must be stopped here. Shared by the strict reader of
/// `fcgrasp grasp` (io/pcd.hpp) and the scan reader (io/scan_file.hpp).
#include <cstdint>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace fcgrasp {

/// What the header declares, as checked by parse_pcd_header.
struct PcdHeader {
    std::vector<std::string> fields;
    std::vector<std::uint64_t> sizes;   ///< bytes per value: 1, 2, 4 or 8
    std::vector<char> types;            ///< 'F', 'I' or 'U' (F only with size 4 or 8)
    std::vector<std::uint64_t> counts;  ///< values per field, in [1, 2^20]
    std::uint64_t width = 0;            ///< WIDTH, or POINTS when the header has no WIDTH
    std::uint64_t height = 1;           ///< HEIGHT, 1 when absent
    std::uint64_t points = 0;           ///< POINTS, < 2^32
    std::uint64_t point_step = 0;       ///< bytes per point
    std::uint64_t values_per_point = 0;
    std::string data;                ///< "ascii", "binary" or "binary_compressed"
    std::uint64_t data_offset = 0;   ///< bytes before the data section
    std::size_t header_lines = 0;    ///< lines up to and including DATA
    std::size_t viewpoint_line = 0;  ///< header line of VIEWPOINT, 0 when absent
    std::vector<double> viewpoint;   ///< the 7 VIEWPOINT numbers (tx ty tz qw qx qy qz) or empty

    /// Index of the field called `name`, or fields.size() when there is none.
    std::size_t find(const std::string& name) const;
};

/// Reads the header from the start of `in` and leaves `in` at the first byte of the data; `in`
/// must be seekable (a file or string stream), since the lines after DATA are looked at too.
/// Throws InputError(subject, "header line N: ...") for a line longer than 64 KiB, a byte that
/// is not printable ASCII, tab or CR (non-ASCII text is allowed in # comments), an unknown entry,
/// a malformed or inconsistent value (VERSION not one number; SIZE, TYPE, COUNT per field; a
/// TYPE/SIZE pair PCL has no type for, e.g. F 2), a missing FIELDS, SIZE, TYPE, POINTS or DATA
/// line, WIDTH x HEIGHT differing from POINTS, a non-finite VIEWPOINT, no DATA line within the
/// first 1 MiB, or a line after DATA that PCL would still read as a header entry (PCL's reader
/// goes on past DATA while lines start with a keyword, so data beginning "COLUMNS" is refused).
PcdHeader parse_pcd_header(const std::string& subject, std::istream& in);

/// Checks the data section that follows the header in `in` against the header, `file_size`
/// being the size of the whole file in bytes: binary data must be exactly POINTS x point size
/// bytes; binary_compressed data needs an 8-byte size prefix whose compressed size is exactly the
/// rest of the file and whose uncompressed size is POINTS x point size and reachable by LZF;
/// ascii data must have exactly POINTS non-empty lines of numbers (nan and inf allowed), each with
/// one value per field element ("line 14: point 3 has 5 values; each point has 6"). Throws
/// InputError(subject, ...); reads `in` to the end for ascii. Nothing is allocated by the size
/// the header claims.
void check_pcd_data(const std::string& subject, const PcdHeader& header, std::istream& in,
                    std::uint64_t file_size);

/// parse_pcd_header and check_pcd_data on a whole file held in memory (the fuzz entry point).
PcdHeader check_pcd_bytes(const std::string& subject, std::string_view bytes);

/// A decimal integer of digits only (no sign, no spaces), at most 20 digits, without overflow.
bool parse_u64(const std::string& text, std::uint64_t& value);

/// A whole token as a number, as PCL's ASCII reader accepts it (a leading '+', nan, inf; values
/// out of range become ±inf or 0 and are checked by the caller).
bool parse_double(std::string_view token, double& value);

}  // namespace fcgrasp
