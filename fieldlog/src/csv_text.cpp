#include "furrow/fieldlog/csv_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "furrow/common/error.hpp"
#include "furrow/common/text.hpp"

namespace furrow::fieldlog {
namespace {

constexpr std::size_t kChunkBytes = 64 * 1024;

void append_utf8(std::string& out, std::uint32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

}  // namespace

std::string trim_blanks(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && is_blank(s[a])) ++a;
  while (b > a && is_blank(s[b - 1])) --b;
  return std::string(s.substr(a, b - a));
}

std::optional<TextEncoding> encoding_named(std::string_view name) {
  if (name == "auto") return TextEncoding::automatic;
  if (name == "utf-8") return TextEncoding::utf8;
  if (name == "utf-16le") return TextEncoding::utf16le;
  if (name == "utf-16be") return TextEncoding::utf16be;
  if (name == "latin-1") return TextEncoding::latin1;
  return std::nullopt;
}

const char* encoding_name(TextEncoding e) {
  switch (e) {
    case TextEncoding::automatic: return "auto";
    case TextEncoding::utf8: return "utf-8";
    case TextEncoding::utf16le: return "utf-16le";
    case TextEncoding::utf16be: return "utf-16be";
    case TextEncoding::latin1: return "latin-1";
  }
  return "?";
}

TextLines::TextLines(std::istream& in, std::string where, TextEncoding encoding)
    : in_(in), where_(std::move(where)), encoding_(encoding) {
  while (buf_.size() < 256 && read_more()) {
  }
  const auto b = [&](std::size_t i) { return i < buf_.size() ? static_cast<unsigned char>(buf_[i]) : 0x100u; };
  TextEncoding marked = TextEncoding::automatic;
  std::size_t mark_bytes = 0;
  if (b(0) == 0xEF && b(1) == 0xBB && b(2) == 0xBF) marked = TextEncoding::utf8, mark_bytes = 3;
  else if (b(0) == 0xFF && b(1) == 0xFE) marked = TextEncoding::utf16le, mark_bytes = 2;
  else if (b(0) == 0xFE && b(1) == 0xFF) marked = TextEncoding::utf16be, mark_bytes = 2;
  if (encoding_ == TextEncoding::automatic && marked != TextEncoding::automatic) {
    encoding_ = marked;
  } else if (encoding_ == TextEncoding::automatic) {
    // No mark: UTF-16 of the ASCII a header is written in has a NUL in every other byte, where
    // UTF-8 text has none. Most characters of the first ones decide it.
    const std::size_t pairs = std::min<std::size_t>(buf_.size(), 256) / 2;
    std::size_t le = 0, be = 0;
    for (std::size_t i = 0; i < pairs; ++i) {
      const bool lo = b(2 * i) == 0, hi = b(2 * i + 1) == 0;
      if (!lo && hi) ++le;
      if (lo && !hi) ++be;
    }
    encoding_ = pairs > 0 && 2 * le > pairs ? TextEncoding::utf16le
              : pairs > 0 && 2 * be > pairs ? TextEncoding::utf16be
                                            : TextEncoding::utf8;
  } else if (marked != TextEncoding::automatic && marked != encoding_) {
    throw Error(where_ + ":1: starts with a " + encoding_name(marked) + " byte order mark, but the encoding given is " +
                encoding_name(encoding_));
  }
  if (marked == encoding_) pos_ = mark_bytes;
}

bool TextLines::read_more() {
  if (!in_) return false;
  buf_.erase(0, pos_);  // what is left of a line; callers count from pos_
  pos_ = 0;
  const std::size_t had = buf_.size();
  buf_.resize(had + kChunkBytes);
  in_.read(buf_.data() + had, static_cast<std::streamsize>(kChunkBytes));
  const auto got = static_cast<std::size_t>(in_.gcount());
  buf_.resize(had + got);
  if (in_.bad()) throw Error(where_ + ": read error after line " + std::to_string(line_no_));
  return got > 0;
}

bool TextLines::next_raw(std::string& bytes) {
  const bool wide = encoding_ == TextEncoding::utf16le || encoding_ == TextEncoding::utf16be;
  const char lf_first = encoding_ == TextEncoding::utf16be ? '\0' : '\n';
  const char lf_second = encoding_ == TextEncoding::utf16be ? '\n' : '\0';
  std::size_t scanned = 0;  // bytes after pos_ known to hold no line end
  for (;;) {
    if (!wide) {
      const auto nl = buf_.find('\n', pos_ + scanned);
      if (nl != std::string::npos) {
        bytes.assign(buf_, pos_, nl - pos_);
        pos_ = nl + 1;
        ++line_no_;
        return true;
      }
      scanned = buf_.size() - pos_;
    } else {
      // pos_ stays on a character boundary: the mark and every line are whole code units.
      std::size_t i = pos_ + scanned;
      for (; i + 1 < buf_.size(); i += 2)
        if (buf_[i] == lf_first && buf_[i + 1] == lf_second) {
          bytes.assign(buf_, pos_, i - pos_);
          pos_ = i + 2;
          ++line_no_;
          return true;
        }
      scanned = i - pos_;
    }
    if (scanned > kMaxCsvLineBytes)
      throw Error(where_ + ":" + std::to_string(line_no_ + 1) + ": a line longer than " +
                  std::to_string(kMaxCsvLineBytes >> 20) + " MiB; is this a CSV export?");
    if (!read_more()) break;
  }
  if (pos_ >= buf_.size()) return false;
  bytes.assign(buf_, pos_);  // the last line, with no line end after it
  pos_ = buf_.size();
  ++line_no_;
  if (wide && bytes.size() % 2 != 0)
    throw Error(at() + ": the file ends in half a UTF-16 character (an odd number of bytes); is it cut short?");
  return true;
}

void TextLines::decode_utf16(std::string_view bytes, std::string& line) const {
  const bool le = encoding_ == TextEncoding::utf16le;
  const std::size_t n = bytes.size() / 2;
  const auto unit = [&](std::size_t k) -> std::uint32_t {
    const auto a = static_cast<unsigned char>(bytes[2 * k]), b = static_cast<unsigned char>(bytes[2 * k + 1]);
    return le ? a | (b << 8) : (a << 8) | b;
  };
  const auto lone = [&](std::uint32_t u, std::size_t k) {
    char buf[96];
    std::snprintf(buf, sizeof buf, ": not valid UTF-16 (a lone surrogate 0x%04X at character %zu)", static_cast<unsigned>(u), k + 1);
    throw Error(at() + buf);
  };
  line.clear();
  line.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t c = unit(k);
    if (c >= 0xD800 && c <= 0xDBFF) {
      const std::uint32_t low = k + 1 < n ? unit(k + 1) : 0;
      if (low < 0xDC00 || low > 0xDFFF) lone(c, k);
      c = 0x10000 + ((c - 0xD800) << 10) + (low - 0xDC00);
      ++k;
    } else if (c >= 0xDC00 && c <= 0xDFFF) {
      lone(c, k);
    }
    append_utf8(line, c);
  }
}

bool TextLines::next(std::string& line) {
  std::string bytes;
  if (!next_raw(bytes)) return false;
  switch (encoding_) {
    case TextEncoding::utf16le:
    case TextEncoding::utf16be:
      decode_utf16(bytes, line);
      break;
    case TextEncoding::latin1:
      // Latin-1 bytes are the code points U+0000..U+00FF. Windows-1252 (catman's ANSI) agrees
      // with it everywhere but 0x80..0x9F, which hold no unit or digit.
      line.clear();
      for (const char ch : bytes) append_utf8(line, static_cast<unsigned char>(ch));
      break;
    default:
      try {
        require_utf8(bytes, at());
      } catch (const Error& e) {
        throw Error(std::string(e.what()) + "; an ANSI export? Give \"encoding\": \"latin-1\" in a --mapping");
      }
      line = std::move(bytes);
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

char detect_delimiter(std::string_view line) {
  bool quoted = false, tab = false;
  for (const char c : line) {
    if (c == '"') quoted = !quoted;
    else if (!quoted && c == ';') return ';';
    else if (!quoted && c == '\t') tab = true;
  }
  return tab ? '\t' : ',';
}

std::vector<std::string> split_cells(std::string_view line, char delimiter) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c != '"') cell += c;
      else if (i + 1 < line.size() && line[i + 1] == '"') cell += '"', ++i;
      else quoted = false;
    } else if (c == delimiter) {
      cells.push_back(trim_blanks(cell));
      cell.clear();
    } else if (c == '"' && trim_blanks(cell).empty()) {
      cell.clear();  // a quote opens a quoted cell only at the cell's start
      quoted = true;
    } else {
      cell += c;
    }
  }
  cells.push_back(trim_blanks(cell));
  return cells;
}

DecimalSeparator resolve_decimal(DecimalSeparator d, char delimiter) {
  if (d != DecimalSeparator::automatic) return d;
  return delimiter == ',' ? DecimalSeparator::point : DecimalSeparator::point_or_comma;
}

std::optional<double> parse_number(std::string_view cell, DecimalSeparator d, std::string& why) {
  why = "is not a number";
  const bool dot = cell.find('.') != std::string_view::npos, comma = cell.find(',') != std::string_view::npos;
  if (dot && comma) {
    why = "is not a number: it has both '.' and ',' (thousands separators are not read)";
    return std::nullopt;
  }
  if (comma && (d == DecimalSeparator::point || d == DecimalSeparator::automatic)) {
    why = "is not a number (the decimal separator is '.')";
    return std::nullopt;
  }
  if (dot && d == DecimalSeparator::comma) {
    why = "is not a number (the decimal separator is ',')";
    return std::nullopt;
  }
  char buf[64];
  if (cell.empty() || cell.size() >= sizeof buf) return std::nullopt;
  std::memcpy(buf, cell.data(), cell.size());
  for (std::size_t i = 0; i < cell.size(); ++i)
    if (buf[i] == ',') buf[i] = '.';
  const char* b = buf;
  const char* e = buf + cell.size();
  if (*b == '+' && e - b > 1 && b[1] != '-' && b[1] != '+') ++b;  // from_chars takes no '+'
  double v = 0;
  const auto [end, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || end != e || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace furrow::fieldlog
