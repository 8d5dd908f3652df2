#include "io/ply.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <utility>

#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

using text::LineReader;
using text::parse_double;
using text::parse_int;
using text::quote_text;
using text::split_tokens;

bool parse_ply_type(std::string_view name, PlyType& type) {
    static const std::pair<const char*, PlyType> kNames[] = {
        {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},
        {"uchar", PlyType::kUint8},    {"uint8", PlyType::kUint8},
        {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
        {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},
        {"int", PlyType::kInt32},      {"int32", PlyType::kInt32},
        {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
        {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
        {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64},
    };
    for (const auto& [text, value] : kNames) {
        if (name == text) {
            type = value;
            return true;
        }
    }
    return false;
}

void integer_range(PlyType type, std::int64_t& lo, std::int64_t& hi) {
    switch (type) {
        case PlyType::kInt8:
            lo = -128, hi = 127;
            return;
        case PlyType::kUint8:
            lo = 0, hi = 255;
            return;
        case PlyType::kInt16:
            lo = -32768, hi = 32767;
            return;
        case PlyType::kUint16:
            lo = 0, hi = 65535;
            return;
        case PlyType::kInt32:
            lo = -2147483648LL, hi = 2147483647LL;
            return;
        case PlyType::kUint32:
            lo = 0, hi = 4294967295LL;
            return;
        default:
            lo = std::numeric_limits<std::int64_t>::min(),
            hi = std::numeric_limits<std::int64_t>::max();
            return;
    }
}

// Where each property's value goes: -1 nowhere, else its slot among the requested scalars.
std::vector<int> scalar_slots(const PlyElement& element, const PlyElementRequest* request) {
    std::vector<int> slots(element.properties.size(), -1);
    if (request == nullptr) return slots;
    for (std::size_t k = 0; k < request->scalars.size(); ++k) {
        slots[request->scalars[k]] = static_cast<int>(k);
    }
    return slots;
}

class PlyBinaryReader {
  public:
    PlyBinaryReader(std::string_view data, std::size_t pos, bool big_endian)
        : data_(data), pos_(pos), big_endian_(big_endian) {}

    bool has(std::size_t n) const { return data_.size() - pos_ >= n; }
    std::size_t remaining() const { return data_.size() - pos_; }

    // Callers check has() first.
    double read_double(PlyType type) {
        switch (type) {
            case PlyType::kFloat32: {
                const std::uint32_t bits = static_cast<std::uint32_t>(read_bits(4));
                float value;
                std::memcpy(&value, &bits, 4);
                return value;
            }
            case PlyType::kFloat64: {
                const std::uint64_t bits = read_bits(8);
                double value;
                std::memcpy(&value, &bits, 8);
                return value;
            }
            default:
                return static_cast<double>(read_int(type));
        }
    }

    std::int64_t read_int(PlyType type) {
        const std::uint64_t bits = read_bits(ply_type_size(type));
        switch (type) {
            case PlyType::kInt8:
                return static_cast<std::int8_t>(bits);
            case PlyType::kUint8:
                return static_cast<std::uint8_t>(bits);
            case PlyType::kInt16:
                return static_cast<std::int16_t>(bits);
            case PlyType::kUint16:
                return static_cast<std::uint16_t>(bits);
            case PlyType::kInt32:
                return static_cast<std::int32_t>(bits);
            case PlyType::kUint32:
                return static_cast<std::uint32_t>(bits);
            default:
                return 0;  // float lists are rejected in the header
        }
    }

    void skip(std::size_t n) { pos_ += n; }

  private:
    std::uint64_t read_bits(std::size_t n) {
        std::uint64_t bits = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const auto byte = static_cast<std::uint64_t>(
                static_cast<unsigned char>(data_[pos_ + (big_endian_ ? i : n - 1 - i)]));
            bits = (bits << 8) | byte;
        }
        pos_ += n;
        return bits;
    }

    std::string_view data_;
    std::size_t pos_;
    bool big_endian_;
};

void read_binary(const std::string& path, const PlyHeader& header, std::string_view data,
                 const std::vector<PlyElementRequest>& requests, std::size_t elements_to_read,
                 PlyRowSink& sink) {
    PlyBinaryReader reader(data, header.data_offset, header.format == PlyFormat::kBinaryBigEndian);
    std::vector<double> values;
    for (std::size_t e = 0; e < elements_to_read; ++e) {
        const PlyElement& element = header.elements[e];
        const PlyElementRequest* request = e < requests.size() ? &requests[e] : nullptr;
        const std::vector<int> slots = scalar_slots(element, request);
        const int index_list = request ? request->index_list : -1;
        values.assign(request ? request->scalars.size() : 0, 0.0);
        std::size_t min_bytes = 0;
        for (const PlyProperty& prop : element.properties) {
            min_bytes += ply_type_size(prop.is_list ? prop.count_type : prop.value_type);
        }
        sink.begin_element(e, min_bytes == 0 ? element.count
                                             : std::min<std::uint64_t>(
                                                   element.count, reader.remaining() / min_bytes));
        for (std::uint64_t i = 0; i < element.count; ++i) {
            const auto truncated = [&]() {
                return PlyTruncatedError(path,
                                         "truncated binary data: the file ends inside element " +
                                             element.name + " " + std::to_string(i) + " of " +
                                             std::to_string(element.count) +
                                             " declared in the header",
                                         element.name, i);
            };
            sink.begin_row(e, 0);
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (!prop.is_list) {
                    const std::size_t size = ply_type_size(prop.value_type);
                    if (!reader.has(size)) throw truncated();
                    if (slots[p] >= 0) {
                        values[static_cast<std::size_t>(slots[p])] =
                            reader.read_double(prop.value_type);
                    } else {
                        reader.skip(size);
                    }
                    continue;
                }
                if (!reader.has(ply_type_size(prop.count_type))) throw truncated();
                const std::int64_t n = reader.read_int(prop.count_type);
                if (n < 0) {
                    throw InputError(path, "element " + element.name + " " + std::to_string(i) +
                                               ": list " + prop.name + " has negative length " +
                                               std::to_string(n));
                }
                const std::size_t bytes =
                    static_cast<std::size_t>(n) * ply_type_size(prop.value_type);
                if (!reader.has(bytes)) throw truncated();
                if (index_list == static_cast<int>(p)) {
                    for (std::int64_t k = 0; k < n; ++k) {
                        sink.index(reader.read_int(prop.value_type));
                    }
                } else {
                    reader.skip(bytes);
                }
            }
            sink.end_row(e, values, 0);
        }
    }
    if (elements_to_read == header.elements.size() && reader.remaining() != 0) {
        throw InputError(path, std::to_string(reader.remaining()) +
                                   " bytes follow the last element declared in the header; the "
                                   "header and the data disagree");
    }
}

void read_ascii(const std::string& path, const PlyHeader& header, std::string_view data,
                const std::vector<PlyElementRequest>& requests, std::size_t elements_to_read,
                PlyRowSink& sink) {
    LineReader lines(data, header.data_offset, header.data_first_line);
    std::string_view line;
    std::vector<std::string_view> tokens;
    std::vector<double> values;
    for (std::size_t e = 0; e < elements_to_read; ++e) {
        const PlyElement& element = header.elements[e];
        const PlyElementRequest* request = e < requests.size() ? &requests[e] : nullptr;
        const std::vector<int> slots = scalar_slots(element, request);
        const int index_list = request ? request->index_list : -1;
        values.assign(request ? request->scalars.size() : 0, 0.0);
        // Each value takes at least two characters.
        const std::size_t min_chars = 2 * element.properties.size();
        sink.begin_element(
            e, min_chars == 0 ? element.count
                              : std::min<std::uint64_t>(
                                    element.count, (data.size() - lines.position()) / min_chars));
        for (std::uint64_t i = 0; i < element.count; ++i) {
            bool got = false;
            while ((got = lines.next(line))) {
                split_tokens(line, tokens);
                if (!tokens.empty()) break;
            }
            if (!got) {
                throw InputError(path, "truncated: the file ends before element " + element.name +
                                           " " + std::to_string(i) + " of " +
                                           std::to_string(element.count) +
                                           " declared in the header");
            }
            const std::string where = "line " + std::to_string(lines.number()) + ": element " +
                                      element.name + " " + std::to_string(i);
            std::size_t t = 0;
            const auto next_token = [&]() -> std::string_view {
                if (t >= tokens.size()) {
                    throw InputError(path, where + " has too few values (" +
                                               std::to_string(tokens.size()) +
                                               ") for its properties in the header");
                }
                return tokens[t++];
            };
            const auto parse_integer = [&](PlyType type, std::string_view token) {
                std::int64_t value = 0;
                std::int64_t lo = 0;
                std::int64_t hi = 0;
                integer_range(type, lo, hi);
                if (!parse_int(token, value) || value < lo || value > hi) {
                    throw InputError(path, where + ": " + quote_text(token) + " is not a valid " +
                                               ply_type_name(type) + " value");
                }
                return value;
            };
            const auto parse_scalar = [&](PlyType type, std::string_view token) {
                if (is_integer_type(type)) return static_cast<double>(parse_integer(type, token));
                double value = 0.0;
                if (!parse_double(token, value)) {
                    throw InputError(path, where + ": " + quote_text(token) + " is not a number");
                }
                return value;
            };
            sink.begin_row(e, lines.number());
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& prop = element.properties[p];
                if (!prop.is_list) {
                    const double value = parse_scalar(prop.value_type, next_token());
                    if (slots[p] >= 0) values[static_cast<std::size_t>(slots[p])] = value;
                    continue;
                }
                const std::int64_t n = parse_integer(prop.count_type, next_token());
                if (n < 0) {
                    throw InputError(path, where + ": list " + prop.name + " has negative length");
                }
                const bool is_index_list = index_list == static_cast<int>(p);
                for (std::int64_t k = 0; k < n; ++k) {
                    const std::string_view token = next_token();
                    if (is_index_list) {
                        sink.index(parse_integer(prop.value_type, token));
                    } else {
                        parse_scalar(prop.value_type, token);
                    }
                }
            }
            if (t != tokens.size()) {
                throw InputError(path, where + " has " + std::to_string(tokens.size()) +
                                           " values, more than its properties in the header use (" +
                                           std::to_string(t) + ")");
            }
            sink.end_row(e, values, lines.number());
        }
    }
    if (elements_to_read != header.elements.size()) return;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (!tokens.empty()) {
            throw InputError(path, "line " + std::to_string(lines.number()) +
                                       ": unexpected data after the last element declared in the "
                                       "header");
        }
    }
}

}  // namespace

const char* ply_type_name(PlyType type) {
    switch (type) {
        case PlyType::kInt8:
            return "char";
        case PlyType::kUint8:
            return "uchar";
        case PlyType::kInt16:
            return "short";
        case PlyType::kUint16:
            return "ushort";
        case PlyType::kInt32:
            return "int";
        case PlyType::kUint32:
            return "uint";
        case PlyType::kFloat32:
            return "float";
        case PlyType::kFloat64:
            return "double";
    }
    return "?";
}

std::size_t ply_type_size(PlyType type) {
    switch (type) {
        case PlyType::kInt8:
        case PlyType::kUint8:
            return 1;
        case PlyType::kInt16:
        case PlyType::kUint16:
            return 2;
        case PlyType::kInt32:
        case PlyType::kUint32:
        case PlyType::kFloat32:
            return 4;
        case PlyType::kFloat64:
            return 8;
    }
    return 0;
}

bool is_integer_type(PlyType type) {
    return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

PlyHeader parse_ply_header(const std::string& path, std::string_view data) {
    PlyHeader header;
    LineReader lines(data);
    std::string_view line;
    std::vector<std::string_view> tokens;
    if (!lines.next(line) || line != "ply") {
        throw InputError(
            path, "line 1: expected 'ply', found " + quote_text(line) + "; this is not a PLY file");
    }
    bool have_format = false;
    bool ended = false;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        const std::string where = "line " + std::to_string(lines.number()) + ": ";
        if (tokens.empty()) continue;
        const std::string_view key = tokens[0];
        if (key == "comment" || key == "obj_info") continue;
        if (key == "end_header") {
            ended = true;
            break;
        }
        if (key == "format") {
            if (tokens.size() != 3) {
                throw InputError(path, where +
                                           "expected 'format <ascii|binary_little_endian|"
                                           "binary_big_endian> 1.0', found " +
                                           quote_text(line));
            }
            if (tokens[1] == "ascii") {
                header.format = PlyFormat::kAscii;
            } else if (tokens[1] == "binary_little_endian") {
                header.format = PlyFormat::kBinaryLittleEndian;
            } else if (tokens[1] == "binary_big_endian") {
                header.format = PlyFormat::kBinaryBigEndian;
            } else {
                throw InputError(path, where + "unknown format " + quote_text(tokens[1]) +
                                           "; expected ascii, binary_little_endian or "
                                           "binary_big_endian");
            }
            have_format = true;
        } else if (key == "element") {
            std::int64_t count = 0;
            if (tokens.size() != 3 || !parse_int(tokens[2], count) || count < 0) {
                throw InputError(path, where + "expected 'element <name> <count >= 0>', found " +
                                           quote_text(line));
            }
            PlyElement element;
            element.name = std::string(tokens[1]);
            element.count = static_cast<std::uint64_t>(count);
            header.elements.push_back(std::move(element));
        } else if (key == "property") {
            if (header.elements.empty()) {
                throw InputError(path, where + "property before any element line");
            }
            PlyProperty prop;
            if (tokens.size() == 5 && tokens[1] == "list") {
                prop.is_list = true;
                if (!parse_ply_type(tokens[2], prop.count_type) ||
                    !parse_ply_type(tokens[3], prop.value_type)) {
                    throw InputError(path, where + "unknown type in " + quote_text(line) +
                                               "; expected char, uchar, short, ushort, int, "
                                               "uint, float or double");
                }
                if (!is_integer_type(prop.count_type)) {
                    throw InputError(path, where +
                                               "list count type must be an integer type, "
                                               "found " +
                                               std::string(tokens[2]));
                }
                prop.name = std::string(tokens[4]);
            } else if (tokens.size() == 3 && tokens[1] != "list") {
                if (!parse_ply_type(tokens[1], prop.value_type)) {
                    throw InputError(path, where + "unknown property type " +
                                               quote_text(tokens[1]) +
                                               "; expected char, uchar, short, ushort, int, "
                                               "uint, float or double");
                }
                prop.name = std::string(tokens[2]);
            } else {
                throw InputError(path, where +
                                           "expected 'property <type> <name>' or 'property "
                                           "list <count type> <value type> <name>', found " +
                                           quote_text(line));
            }
            header.elements.back().properties.push_back(std::move(prop));
        } else {
            throw InputError(path, where + "unexpected header line " + quote_text(line));
        }
    }
    if (!ended) throw InputError(path, "the PLY header has no end_header line");
    if (!have_format) throw InputError(path, "the PLY header has no format line");
    header.data_offset = lines.position();
    header.data_first_line = lines.number() + 1;
    return header;
}

std::uint64_t ply_face_count(const std::string& path) {
    constexpr std::size_t kMaxHeader = std::size_t{1} << 20;
    text::check_input_file(path, "a PLY file");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw InputError(
            path, std::string("cannot be opened for reading (") + std::strerror(errno) + ")");
    }
    // Read until the end_header line is complete (binary data may follow it).
    std::string header;
    char chunk[4096];
    const auto complete = [&header]() {
        const std::size_t at = header.find("end_header");
        return at != std::string::npos && header.find('\n', at) != std::string::npos;
    };
    while (header.size() < kMaxHeader && !complete()) {
        in.read(chunk, sizeof(chunk));
        if (in.gcount() == 0) break;
        header.append(chunk, static_cast<std::size_t>(in.gcount()));
    }

    LineReader lines(header);
    std::string_view line;
    std::vector<std::string_view> tokens;
    if (!lines.next(line) || line != "ply") {
        throw InputError(
            path, "line 1: expected 'ply', found " + quote_text(line) + "; this is not a PLY file");
    }
    std::uint64_t faces = 0;
    while (lines.next(line)) {
        split_tokens(line, tokens);
        if (tokens.empty()) continue;
        if (tokens[0] == "end_header") return faces;
        if (tokens[0] == "element" && tokens.size() >= 2 && tokens[1] == "face") {
            std::int64_t count = 0;
            if (tokens.size() != 3 || !parse_int(tokens[2], count) || count < 0) {
                throw InputError(path, "line " + std::to_string(lines.number()) +
                                           ": expected 'element face <count >= 0>', found " +
                                           quote_text(line));
            }
            faces = static_cast<std::uint64_t>(count);
        }
    }
    throw InputError(path, "the PLY header has no end_header line (read " +
                               std::to_string(header.size()) + " bytes)");
}

void read_ply_data(const std::string& path, const PlyHeader& header, std::string_view data,
                   const std::vector<PlyElementRequest>& requests, std::size_t elements_to_read,
                   PlyRowSink& sink) {
    elements_to_read = std::min(elements_to_read, header.elements.size());
    if (header.format == PlyFormat::kAscii) {
        read_ascii(path, header, data, requests, elements_to_read, sink);
    } else {
        read_binary(path, header, data, requests, elements_to_read, sink);
    }
}

}  // namespace fcgrasp
