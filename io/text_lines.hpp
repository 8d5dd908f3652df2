#pragma once
/// Text helpers shared by the readers of text file formats (PLY, OBJ, STL): lines counted for
/// messages, tokens, locale-independent numbers and whole-file reads.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fcgrasp::text {

/// "line N: " for a 1-based line, "" for line 0 (binary input has no lines).
std::string line_prefix(std::size_t line);

/// `text` in single quotes, cut to 40 characters ("..." marks the cut), for messages.
std::string quote_text(std::string_view text);

/// ASCII white space (space, \t, \r, \n, \v, \f).
bool is_space(char c);

/// Splits `line` at white space into `tokens` (cleared first); views into `line`.
void split_tokens(std::string_view line, std::vector<std::string_view>& tokens);

/// A whole token as a double (std::from_chars: locale independent, a leading '+' allowed, nan
/// and inf accepted); false for trailing characters or a value out of range.
bool parse_double(std::string_view token, double& value);

/// A whole token as a decimal integer (a leading '+' allowed); false for anything else or
/// overflow.
bool parse_int(std::string_view token, std::int64_t& value);

/// The extension of `path` in lower case, with its dot (".ply"), or "" when it has none.
std::string lower_extension(const std::string& path);

/// Throws InputError(path, "file not found; expected <expected>") or "is a directory; ...".
void check_input_file(const std::string& path, const std::string& expected);

/// check_input_file, then the whole file's bytes. Throws InputError(path, ...) when it cannot be
/// opened or read.
std::string read_whole_file(const std::string& path, const std::string& expected);

/// Iterates over '\n'-terminated lines (a trailing '\r' removed), counting them (1-based) for
/// error messages.
class LineReader {
  public:
    /// Starts at byte `start` of `text`, whose line is numbered `first_line`.
    LineReader(std::string_view text, std::size_t start = 0, std::size_t first_line = 1)
        : text_(text), pos_(start), next_line_(first_line) {}

    /// The next line into `line`; false at the end of the text.
    bool next(std::string_view& line);
    /// Number of the line last returned by next().
    std::size_t number() const { return number_; }
    /// Byte offset of the next line.
    std::size_t position() const { return pos_; }

  private:
    std::string_view text_;
    std::size_t pos_;
    std::size_t next_line_;
    std::size_t number_ = 0;
};

}  // namespace fcgrasp::text
