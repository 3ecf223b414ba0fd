#pragma once
// The text of other loggers' CSV exports, as furrow reads it: HBM catman and Dewesoft write
// UTF-8, UTF-16 ("Unicode") or ANSI text, `;`, tab or `,` between cells, quoted cells, and a
// decimal comma where Windows is set to a European language. Lines are decoded one at a time to
// UTF-8, so an export of hundreds of megabytes is never held in memory.
#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace furrow::fieldlog {

enum class TextEncoding { automatic, utf8, utf16le, utf16be, latin1 };

// "auto", "utf-8", "utf-16le", "utf-16be", "latin-1" (the mapping's words), and back.
std::optional<TextEncoding> encoding_named(std::string_view name);
const char* encoding_name(TextEncoding e);

// The lines of a byte stream as UTF-8 without their line end (LF or CRLF). `automatic` reads a
// byte order mark (UTF-8, UTF-16LE, UTF-16BE), else tells UTF-16 by the NUL bytes of its first
// characters, else takes UTF-8. A stated encoding is used as stated; a byte order mark of
// another one is an error. Errors are furrow::Error naming "where:line".
class TextLines {
 public:
  TextLines(std::istream& in, std::string where, TextEncoding encoding = TextEncoding::automatic);

  // The next line; false at the end of the input.
  bool next(std::string& line);
  // The line last returned, counted from 1.
  std::size_t line_no() const { return line_no_; }
  // "where:line", for messages.
  std::string at() const { return where_ + ":" + std::to_string(line_no_); }
  // The encoding read: the stated one, or what `automatic` found.
  TextEncoding encoding() const { return encoding_; }

 private:
  bool read_more();
  bool next_raw(std::string& bytes);
  void decode_utf16(std::string_view bytes, std::string& line) const;

  std::istream& in_;
  std::string where_;
  TextEncoding encoding_;
  std::string buf_;  // bytes read and not yet returned start at pos_
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
};

// A line longer than this is refused: no export has one, and a file that is not text at all
// would otherwise be read whole to find its first line end.
inline constexpr std::size_t kMaxCsvLineBytes = 1 << 20;

// The delimiter of a header line: `;` if it has one outside quotes, else a tab, else `,`.
char detect_delimiter(std::string_view line);

// `s` without the spaces, tabs and CRs at its ends.
std::string trim_blanks(std::string_view s);

// The cells of a line: quotes ("..." with "" for a quote) taken off, spaces and tabs trimmed.
std::vector<std::string> split_cells(std::string_view line, char delimiter);

// `point_or_comma` is what "auto" becomes with a `;` or tab delimiter: a cell with a comma and no
// dot has a decimal comma. With a `,` delimiter "auto" is `point`.
enum class DecimalSeparator { automatic, point, comma, point_or_comma };
DecimalSeparator resolve_decimal(DecimalSeparator d, char delimiter);

// The number in a trimmed cell, read the same in every locale (no thousands separators; a
// leading '+' is allowed), or nullopt with the reason in `why` ("is not a number", ...).
std::optional<double> parse_number(std::string_view cell, DecimalSeparator d, std::string& why);

}  // namespace furrow::fieldlog
