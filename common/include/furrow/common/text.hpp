#pragma once
// Text that crosses a boundary (HTTP, command line, files, the database) is UTF-8 or it is
// refused: a byte that is not would otherwise travel on until a JSON writer throws on it, far
// from where it came in. These check it, say where it breaks, and make any text safe to echo.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace furrow {

// Offset of the first byte that does not start or continue a well-formed UTF-8 sequence
// (RFC 3629: no overlongs, no surrogates, nothing past U+10FFFF), or nullopt if all is well.
std::optional<std::size_t> first_invalid_utf8(std::string_view s);
inline bool is_valid_utf8(std::string_view s) { return !first_invalid_utf8(s); }

// `s` with every ill-formed byte replaced by U+FFFD, so that it can be echoed in a message or
// written as JSON; valid text comes back unchanged.
std::string to_valid_utf8(std::string_view s);

// For quoting text from outside (a file's cell, a server's reply) in a message: `s` as valid
// UTF-8 (as to_valid_utf8) with every control character written out (NUL as \0, tab as \t,
// others as \x01 or \u0085), so that a NUL does not cut the message short and no byte of it
// moves a terminal's cursor. Backslashes are left as they are.
std::string printable_text(std::string_view s);

// For a URL's query value or path segment: every byte but the unreserved ones (letters, digits,
// "-", "_", ".", "~") as %XX (RFC 3986), so that "#", "&", "+" and spaces arrive as written.
std::string percent_encoded(std::string_view s);

// Throws furrow::Error "<where>: not valid UTF-8 (byte 0xFF at offset 3)" unless `s` is.
void require_utf8(std::string_view s, const std::string& where);

}  // namespace furrow
