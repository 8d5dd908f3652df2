#include "io/pcd_header.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "grasp/error.hpp"
#include "io/text_lines.hpp"

namespace fcgrasp {

namespace {

// Headers are a few hundred bytes; the cap stops a binary file without newlines from being read
// whole as "header".
constexpr std::uint64_t kMaxHeaderBytes = 1 << 20;
// A generous bound (a FIELDS line of thousands of names fits); it keeps what is held of one line
// small when a binary file is read as header.
constexpr std::size_t kMaxHeaderLineBytes = 1 << 16;
constexpr std::uint64_t kMaxCount = 1 << 20;
// An LZF back-reference expands 3 bytes to at most 264, so no valid stream grows beyond this.
constexpr std::uint64_t kMaxLzfExpansion = 89;

// PCL splits header and ascii lines on space, tab and carriage return only; splitting the same way
// means we read the same tokens PCL will (anything else stays inside a token and is rejected).
std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> tokens;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    return tokens;
}

// Text of the file for a message: at most 60 characters, control and non-ASCII bytes as \xNN, so a
// binary file cannot put raw bytes on the terminal.
std::string printable(std::string_view text) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (std::size_t i = 0; i < text.size() && i < 60; ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        if (c >= 0x20 && c < 0x7f) {
            out += static_cast<char>(c);
        } else {
            out += std::string("\\x") + hex[c >> 4] + hex[c & 15];
        }
    }
    return text.size() > 60 ? out + "..." : out;
}

// One line of the file, of which only a bounded part is held.
struct RawLine {
    std::string text;          // the line without '\n', cut after kMaxHeaderLineBytes + 1 bytes
    std::uint64_t length = 0;  // bytes of the whole line, without '\n'
    bool newline = false;      // ended by '\n', not by the end of the stream
    std::string word;  // the first word after white space, as PCL's `sstream >> line_type` takes it
};

// The next line of `in` into `line`; false at the end of the stream. The rest of a line longer
// than the bound is skipped, not held, so a file without newlines is not read whole as "header".
bool read_line(std::streambuf& in, RawLine& line) {
    constexpr std::size_t kMaxWord = 16;  // longer than every keyword
    line = RawLine{};
    bool word_done = false;
    for (int c = in.sbumpc(); c != std::char_traits<char>::eof(); c = in.sbumpc()) {
        const auto ch = static_cast<char>(c);
        if (ch == '\n') {
            line.newline = true;
            return true;
        }
        ++line.length;
        if (line.text.size() <= kMaxHeaderLineBytes) line.text += ch;
        if (word_done) continue;
        if (!text::is_space(ch)) {
            if (line.word.size() < kMaxWord) line.word += ch;
        } else if (!line.word.empty()) {
            word_done = true;
        }
    }
    return line.length > 0;
}

// Bytes a header line may hold: printable ASCII, and tab and carriage return, which PCL splits at
// as we do. Other control bytes (NUL, \v, \f, ...) are read differently by PCL's two tokenizers
// and mean a binary or corrupt file; non-ASCII text (UTF-8) is allowed in # comments only, which
// PCL skips.
void check_header_bytes(const std::string& subject, const std::string& where,
                        const std::string& line) {
    const bool comment = !line.empty() && line[0] == '#';
    for (std::size_t i = 0; i < line.size(); ++i) {
        const auto c = static_cast<unsigned char>(line[i]);
        if ((c >= 0x20 && c < 0x7f) || c == '\t' || c == '\r' || (comment && c >= 0x80)) continue;
        throw InputError(subject, where + "'" + printable(line) + "' has the byte " +
                                      printable(line.substr(i, 1)) + " at column " +
                                      std::to_string(i + 1) +
                                      ", which is not printable ASCII; a PCD header is text up "
                                      "to and including its DATA line");
    }
}

// PCL's header reader does not stop at DATA: it goes on reading lines as header entries, skipping
// empty lines, comments and VERSION, until a line's first word does not start with a keyword (a
// prefix test: "COLUMNS\x00..." is COLUMNS). Data that looks like such a line would be read as
// header (found by fuzz_pcd: binary data starting "COLUMNS" made PCL allocate exabytes), so the
// lines PCL would read are checked here, and `in` is put back at the first byte of the data.
void check_lines_after_data(const std::string& subject, std::istream& in, std::size_t data_line) {
    static constexpr std::array<std::string_view, 10> kKeywords = {
        "FIELDS", "COLUMNS", "SIZE",      "TYPE",   "COUNT",
        "WIDTH",  "HEIGHT",  "VIEWPOINT", "POINTS", "DATA"};
    std::streambuf& buf = *in.rdbuf();
    const std::streampos data_start = buf.pubseekoff(0, std::ios::cur, std::ios::in);
    if (data_start == std::streampos(-1)) {
        throw std::invalid_argument("parse_pcd_header: the stream must be seekable");
    }
    RawLine raw;
    for (std::size_t line_number = data_line + 1; read_line(buf, raw); ++line_number) {
        if (raw.length == 0) continue;
        const std::string_view word = raw.word;
        if (word.substr(0, 1) == "#" || word.substr(0, 7) == "VERSION") continue;
        const auto keyword = std::find_if(kKeywords.begin(), kKeywords.end(),
                                          [&](auto k) { return word.substr(0, k.size()) == k; });
        if (keyword == kKeywords.end()) break;
        throw InputError(
            subject, "header line " + std::to_string(line_number) + ": '" + printable(raw.text) +
                         "' follows the DATA line but starts with " + std::string(*keyword) +
                         ", which PCL would read as one more header entry; the data "
                         "must not start with a header keyword (a corrupt file?)");
    }
    buf.pubseekpos(data_start, std::ios::in);
    in.clear();
}

// A (TYPE, SIZE) pair PCL's getFieldType maps to a type; others become an unknown datatype of
// size 0 in PCL, which breaks its point size.
bool pcl_has_type(char type, std::uint64_t size) {
    if (type == 'F') return size == 4 || size == 8;
    return (type == 'I' || type == 'U') && (size == 1 || size == 2 || size == 4 || size == 8);
}

}  // namespace

bool parse_u64(const std::string& text, std::uint64_t& value) {
    if (text.empty() || text.size() > 20 ||
        text.find_first_not_of("0123456789") != std::string::npos)
        return false;
    errno = 0;
    char* end = nullptr;
    const unsigned long long parsed = std::strtoull(text.c_str(), &end, 10);
    if (errno == ERANGE || *end != '\0') return false;
    value = parsed;
    return true;
}

// Accepts what PCL's ASCII reader accepts as a value, including nan and inf (rejected or dropped
// later with the point's index).
bool parse_double(std::string_view token, double& value) {
    if (!token.empty() && token.front() == '+') token.remove_prefix(1);
    if (token.empty()) return false;
    const char* end = token.data() + token.size();
    const auto result = std::from_chars(token.data(), end, value);
    return (result.ec == std::errc() || result.ec == std::errc::result_out_of_range) &&
           result.ptr == end;
}

std::size_t PcdHeader::find(const std::string& name) const {
    return static_cast<std::size_t>(std::find(fields.begin(), fields.end(), name) - fields.begin());
}

PcdHeader parse_pcd_header(const std::string& subject, std::istream& in) {
    PcdHeader header;
    bool have_width = false, have_height = false, have_points = false;
    std::size_t size_line = 0, type_line = 0;
    std::vector<std::string> seen;
    std::uint64_t consumed = 0;
    std::size_t line_number = 0;
    RawLine raw;
    const std::string& line = raw.text;
    while (header.data.empty()) {
        if (!read_line(*in.rdbuf(), raw)) {
            throw InputError(subject, "the PCD header ends without a DATA line (after " +
                                          std::to_string(line_number) + " lines)");
        }
        ++line_number;
        consumed += raw.length + (raw.newline ? 1 : 0);
        const std::string where = "header line " + std::to_string(line_number) + ": ";
        if (raw.length > kMaxHeaderLineBytes) {
            throw InputError(subject, where + "longer than " + std::to_string(kMaxHeaderLineBytes) +
                                          " bytes; PCD header lines are short text (is this a "
                                          "PCD file?)");
        }
        if (consumed > kMaxHeaderBytes) {
            throw InputError(subject,
                             "no DATA line within the first 1 MiB; this is not a PCD file");
        }
        // PCL's header parser crashes on a line of only white space (found by fuzz_pcd) and
        // ignores a line that starts with it, so neither may reach PCL.
        if (!line.empty() && (line[0] == ' ' || line[0] == '\t' || line[0] == '\r')) {
            throw InputError(subject, where +
                                          "starts with white space; PCD header lines start with "
                                          "their keyword or #, and blank lines must be empty");
        }
        check_header_bytes(subject, where, line);
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty() || tokens[0][0] == '#') continue;
        const std::string& key = tokens[0];
        const std::size_t n = tokens.size() - 1;
        const auto check_count = [&](const char* what) {
            if (header.fields.empty()) throw InputError(subject, where + what + " before FIELDS");
            if (n != header.fields.size()) {
                throw InputError(subject, where + what + " has " + std::to_string(n) +
                                              " entries but FIELDS has " +
                                              std::to_string(header.fields.size()));
            }
        };
        const std::string canonical = key == "COLUMNS" ? "FIELDS" : key;
        if (std::find(seen.begin(), seen.end(), canonical) != seen.end()) {
            throw InputError(
                subject, where + "a second " + printable(key) + " line; each entry appears once");
        }
        if (key == "VERSION") {
            // PCL reads every version (.5, .6, .7) the same way; only the form is checked.
            double version = 0.0;
            if (n != 1 || !parse_double(tokens[1], version) || !std::isfinite(version)) {
                throw InputError(subject, where +
                                              "VERSION must be one number such as 0.7, found '" +
                                              printable(line) + "'");
            }
        } else if (key == "FIELDS" || key == "COLUMNS") {
            if (n == 0) throw InputError(subject, where + key + " lists no fields");
            header.fields.assign(tokens.begin() + 1, tokens.end());
            header.sizes.assign(n, 4);
            header.types.assign(n, 'F');
            header.counts.assign(n, 1);
        } else if (key == "SIZE") {
            check_count("SIZE");
            for (std::size_t i = 0; i < n; ++i) {
                std::uint64_t size = 0;
                if (!parse_u64(tokens[i + 1], size) ||
                    (size != 1 && size != 2 && size != 4 && size != 8)) {
                    throw InputError(subject, where + "SIZE " + printable(tokens[i + 1]) +
                                                  " of field " + printable(header.fields[i]) +
                                                  " must be 1, 2, 4 or 8");
                }
                header.sizes[i] = size;
            }
            size_line = line_number;
        } else if (key == "TYPE") {
            check_count("TYPE");
            for (std::size_t i = 0; i < n; ++i) {
                const std::string& type = tokens[i + 1];
                if (type != "F" && type != "I" && type != "U") {
                    throw InputError(subject, where + "TYPE " + printable(type) + " of field " +
                                                  printable(header.fields[i]) +
                                                  " is unknown; it must be F, I or U");
                }
                header.types[i] = type[0];
            }
            type_line = line_number;
        } else if (key == "COUNT") {
            check_count("COUNT");
            for (std::size_t i = 0; i < n; ++i) {
                std::uint64_t count = 0;
                if (!parse_u64(tokens[i + 1], count) || count < 1 || count > kMaxCount) {
                    throw InputError(subject, where + "COUNT " + printable(tokens[i + 1]) +
                                                  " of field " + printable(header.fields[i]) +
                                                  " must be a whole number in [1, 1048576]");
                }
                header.counts[i] = count;
            }
        } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
            std::uint64_t value = 0;
            if (n != 1 || !parse_u64(tokens[1], value) || value > 0xffffffffULL) {
                throw InputError(subject, where + key +
                                              " must be one whole number < 2^32, found '" +
                                              printable(line) + "'");
            }
            if (key == "WIDTH") {
                header.width = value, have_width = true;
            } else if (key == "HEIGHT") {
                header.height = value, have_height = true;
            } else {
                header.points = value, have_points = true;
            }
        } else if (key == "VIEWPOINT") {
            header.viewpoint.assign(n, 0.0);
            bool ok = n == 7;
            for (std::size_t i = 0; ok && i < n; ++i)
                ok = parse_double(tokens[i + 1], header.viewpoint[i]) &&
                     std::isfinite(header.viewpoint[i]);
            if (!ok) {
                throw InputError(subject, where +
                                              "VIEWPOINT needs 7 finite numbers (tx ty tz qw qx "
                                              "qy qz), found '" +
                                              printable(line) + "'");
            }
            header.viewpoint_line = line_number;
        } else if (key == "DATA") {
            if (n != 1 || (tokens[1] != "ascii" && tokens[1] != "binary" &&
                           tokens[1] != "binary_compressed")) {
                throw InputError(subject, where +
                                              "DATA must be ascii, binary or binary_compressed, "
                                              "found '" +
                                              printable(line) + "'");
            }
            header.data = tokens[1];
            header.data_offset = consumed;
            header.header_lines = line_number;
        } else if (double number = 0.0; parse_double(key, number)) {
            throw InputError(subject, where + "'" + printable(line) +
                                          "' is data, but no DATA line came before it; the "
                                          "header needs DATA ascii, binary or binary_compressed");
        } else {
            throw InputError(subject, where + "unknown header entry '" + printable(key) +
                                          "'; expected VERSION, FIELDS, SIZE, TYPE, COUNT, "
                                          "WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA");
        }
        seen.push_back(canonical);
    }
    if (header.fields.empty()) throw InputError(subject, "the PCD header has no FIELDS line");
    if (size_line == 0 || type_line == 0) {
        throw InputError(subject, std::string("the PCD header has no ") +
                                      (size_line != 0 ? "TYPE" : "SIZE") + " line");
    }
    for (std::size_t i = 0; i < header.fields.size(); ++i) {
        if (!pcl_has_type(header.types[i], header.sizes[i])) {
            throw InputError(subject,
                             "header line " + std::to_string(std::max(size_line, type_line)) +
                                 ": field " + printable(header.fields[i]) + " has TYPE " +
                                 header.types[i] + " with SIZE " + std::to_string(header.sizes[i]) +
                                 "; F needs SIZE 4 or 8, I and U need 1, 2, 4 or 8");
        }
    }
    // PCL takes the count from POINTS and refuses a file without it.
    if (!have_points) throw InputError(subject, "the PCD header has no POINTS line");
    if (!have_height) header.height = 1;
    if (!have_width) header.width = header.height == 0 ? 0 : header.points / header.height;
    if (header.width * header.height != header.points) {
        throw InputError(subject, "the PCD header's WIDTH x HEIGHT (" +
                                      std::to_string(header.width) + " x " +
                                      std::to_string(header.height) + ") differs from POINTS " +
                                      std::to_string(header.points));
    }
    for (std::size_t i = 0; i < header.fields.size(); ++i) {
        header.point_step += header.sizes[i] * header.counts[i];
        header.values_per_point += header.counts[i];
    }
    check_lines_after_data(subject, in, header.header_lines);
    return header;
}

void check_pcd_data(const std::string& subject, const PcdHeader& header, std::istream& in,
                    std::uint64_t file_size) {
    const std::uint64_t available = file_size - std::min(file_size, header.data_offset);
    // points < 2^32 and point_step < 2^20 * 8 * 2^19 fields, so the product cannot wrap.
    const std::uint64_t declared = header.points * header.point_step;
    const std::string claim = "the header declares " + std::to_string(header.points) +
                              " points of " + std::to_string(header.point_step) + " bytes";
    if (header.data == "binary") {
        if (available < declared) {
            throw InputError(subject, "truncated: " + claim + " (" + std::to_string(declared) +
                                          " bytes of binary data) but only " +
                                          std::to_string(available) + " bytes follow the header");
        }
        if (available > declared) {
            throw InputError(subject, claim + " (" + std::to_string(declared) +
                                          " bytes of binary data) but " +
                                          std::to_string(available) +
                                          " bytes follow the header; POINTS is smaller than the "
                                          "data");
        }
        return;
    }
    if (header.data == "binary_compressed") {
        unsigned char sizes[8];
        if (available < 8 || !in.read(reinterpret_cast<char*>(sizes), 8)) {
            throw InputError(subject,
                             "truncated: binary_compressed data needs an 8-byte size prefix but "
                             "only " +
                                 std::to_string(available) + " bytes follow the header");
        }
        const auto le32 = [&](int at) {
            return static_cast<std::uint64_t>(sizes[at]) |
                   (static_cast<std::uint64_t>(sizes[at + 1]) << 8) |
                   (static_cast<std::uint64_t>(sizes[at + 2]) << 16) |
                   (static_cast<std::uint64_t>(sizes[at + 3]) << 24);
        };
        const std::uint64_t compressed = le32(0);
        const std::uint64_t uncompressed = le32(4);
        if (compressed > available - 8) {
            throw InputError(subject, "truncated: the compressed block claims " +
                                          std::to_string(compressed) + " bytes but only " +
                                          std::to_string(available - 8) + " follow");
        }
        // Bytes after the compressed block are allowed: PCL's own writer leaves padding there
        // (its test scans milk.pcd and table_scene_mug_stereo_textured.pcd have some).
        if (uncompressed != declared) {
            throw InputError(subject, claim + " but the compressed block unpacks to " +
                                          std::to_string(uncompressed) + " bytes");
        }
        if (declared > 0 && compressed == 0) {
            throw InputError(subject, "corrupt: " + claim + " but the compressed block is empty");
        }
        if (uncompressed > kMaxLzfExpansion * compressed + 64) {
            throw InputError(subject, "corrupt: " + claim + ", which " +
                                          std::to_string(compressed) +
                                          " bytes of compressed data cannot hold");
        }
        return;
    }
    // ascii: counting the rows here (cheap, no allocation) gives exact messages.
    // PCL reads a malformed number as 0 without complaint, so every value is checked here.
    std::uint64_t rows = 0;
    std::size_t line_number = header.header_lines;
    for (std::string line; std::getline(in, line);) {
        ++line_number;
        const std::vector<std::string> tokens = split(line);
        if (tokens.empty()) continue;
        const std::string where =
            "line " + std::to_string(line_number) + ": point " + std::to_string(rows);
        if (rows == header.points) {
            throw InputError(subject, where + ": the ascii data has more points than POINTS " +
                                          std::to_string(header.points));
        }
        if (tokens.size() != header.values_per_point) {
            throw InputError(subject, where + " has " + std::to_string(tokens.size()) +
                                          " values; each point has " +
                                          std::to_string(header.values_per_point));
        }
        double value = 0.0;
        for (const std::string& token : tokens) {
            if (!parse_double(token, value)) {
                throw InputError(subject, where + ": '" + printable(token) + "' is not a number");
            }
        }
        ++rows;
    }
    if (rows < header.points) {
        throw InputError(subject, "truncated: the ascii data has " + std::to_string(rows) +
                                      " points but the header declares " +
                                      std::to_string(header.points));
    }
}

PcdHeader check_pcd_bytes(const std::string& subject, std::string_view bytes) {
    std::istringstream in{std::string(bytes)};
    const PcdHeader header = parse_pcd_header(subject, in);
    check_pcd_data(subject, header, in, bytes.size());
    return header;
}

}  // namespace fcgrasp
