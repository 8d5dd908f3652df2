#pragma once
/// The one PLY reader (ascii, binary_little_endian, binary_big_endian), shared by the mesh loader
/// (vertex x y z and face vertex_indices) and the scan loader (vertex x y z and nx ny nz): the
/// header into elements and properties, then the data row by row into a sink that takes the
/// properties it asked for.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grasp/error.hpp"

namespace fcgrasp {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

/// The header's name of a type ("char", "uchar", ..., "float", "double").
const char* ply_type_name(PlyType type);
/// Bytes of one value in binary data.
std::size_t ply_type_size(PlyType type);
/// Every type but float and double.
bool is_integer_type(PlyType type);

struct PlyProperty {
    std::string name;
    bool is_list = false;
    PlyType count_type = PlyType::kUint8;  ///< lists only; always an integer type
    PlyType value_type = PlyType::kFloat32;
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;  ///< rows declared in the header
    std::vector<PlyProperty> properties;
};

struct PlyHeader {
    PlyFormat format = PlyFormat::kAscii;
    std::vector<PlyElement> elements;
    std::size_t data_offset = 0;      ///< bytes before the data
    std::size_t data_first_line = 0;  ///< line number of the first data line (ascii)
};

/// Parses the header at the start of `data` (the file's bytes, or its first bytes). Throws
/// InputError(path, "line N: ...") for a first line other than `ply`, a malformed format,
/// element or property line, an unknown type, a list count of a non-integer type, a property
/// before any element or an unknown header line; InputError(path, ...) when there is no
/// end_header or format line.
PlyHeader parse_ply_header(const std::string& path, std::string_view data);

/// Number of faces a PLY file's header declares (`element face N`), 0 when it declares no face
/// element; reads the header only and looks at nothing but the face element. Throws
/// InputError(path, ...) for a missing or unreadable file, a file that does not start with
/// `ply`, or a header without end_header in its first 1 MiB.
std::uint64_t ply_face_count(const std::string& path);

/// What read_ply_data passes on from the rows of one element.
struct PlyElementRequest {
    /// Scalar properties (indices into PlyElement::properties) whose values end_row receives, in
    /// this order. Integers are range checked in ascii data; values are as stored (a float is the
    /// text's nearest double in ascii data, the stored float32 in binary data).
    std::vector<std::size_t> scalars;
    /// A list property of integers whose items are passed to PlyRowSink::index, or -1.
    int index_list = -1;
};

/// Receives the rows read by read_ply_data. `line` is the row's 1-based line in ascii data, 0 in
/// binary data.
class PlyRowSink {
  public:
    virtual ~PlyRowSink() = default;
    /// Before the rows of `element`: at most `rows_bound` rows, bounded by what the data can
    /// hold (so that a lying count cannot force a huge reservation).
    virtual void begin_element(std::size_t /*element*/, std::uint64_t /*rows_bound*/) {}
    /// Before the properties of one row.
    virtual void begin_row(std::size_t /*element*/, std::size_t /*line*/) {}
    /// One item of the requested index list, in file order.
    virtual void index(std::int64_t /*value*/) {}
    /// After the row: the values of the requested scalars.
    virtual void end_row(std::size_t /*element*/, const std::vector<double>& /*scalars*/,
                         std::size_t /*line*/) {}
};

/// Thrown by read_ply_data for binary data that ends inside a row (an InputError whose message says
/// so); names the element and the row for callers that word it their own way.
class PlyTruncatedError : public InputError {
  public:
    PlyTruncatedError(const std::string& path, std::string message, std::string element,
                      std::uint64_t row)
        : InputError(path, std::move(message)), element_(std::move(element)), row_(row) {}
    const std::string& element() const { return element_; }
    std::uint64_t row() const { return row_; }

  private:
    std::string element_;
    std::uint64_t row_;
};

/// Reads the data of the first `elements_to_read` elements of `header` from `data` (the whole
/// file), passing each element's requested values (`requests[e]`; elements past the end of
/// `requests` pass nothing) to `sink`. When all elements are read, nothing but white space (ascii)
/// or nothing at all (binary) may follow them; otherwise the rest of the file is not looked at.
/// Throws InputError(path, ...) for truncated data (PlyTruncatedError in binary data), a malformed
/// or out-of-range value, a negative list length, too few or too many values on an ascii line, or
/// data after the last element.
void read_ply_data(const std::string& path, const PlyHeader& header, std::string_view data,
                   const std::vector<PlyElementRequest>& requests, std::size_t elements_to_read,
                   PlyRowSink& sink);

}  // namespace fcgrasp
