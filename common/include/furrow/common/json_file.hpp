#pragma once
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"

namespace furrow {

// Deeper nesting than this is refused while parsing: no file or request of furrow's needs a
// tenth of it, and a recursive writer or comparison on a million nested arrays overflows the
// stack.
inline constexpr int kMaxJsonDepth = 64;

// Parses JSON text. Errors are furrow::Error and name `where` and the line; a number too large
// for a double (1e999) names the field it was given for ("field 'runs[2].depth_mm'"), and
// nesting deeper than `max_depth` is refused. Strings must be valid UTF-8 (the parser's rule).
nlohmann::json parse_json_text(std::string_view text, const std::string& where, int max_depth = kMaxJsonDepth);

// Reads and parses a JSON file with parse_json_text; errors name the file and the line.
nlohmann::json read_json_file(const std::filesystem::path& path);

// Serialises JSON for output without ever throwing: a string that is not valid UTF-8 (which no
// boundary should have let in) is written with U+FFFD in place of the bad bytes.
std::string dump_json(const nlohmann::json& j, int indent = -1);

// Reads a whole file into a string; a missing or unreadable file is an Error naming it.
std::string read_text_file(const std::filesystem::path& path);

// A view of one JSON object that knows where it came from ("layout.json: fields[3]"), so that
// every complaint names the file and the field. Unknown keys are an error: a misspelt key
// silently ignored is a calibration silently wrong.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string where);

  const std::string& where() const { return where_; }
  const nlohmann::json& raw() const { return j_; }
  bool has(std::string_view key) const;
  // The value at `key`, of any type; throws naming the field when it is missing.
  const nlohmann::json& get(std::string_view key) const { return at(key); }

  // Throws unless every key is one of `allowed`.
  void only(std::initializer_list<std::string_view> allowed) const;
  void only(const std::vector<std::string_view>& allowed) const;

  [[noreturn]] void fail(std::string_view key, const std::string& what) const;

  double number(std::string_view key) const;
  double number_or(std::string_view key, double fallback) const;
  // A number > 0 (required), or one >= 0 (with a fallback); the failure names the field.
  double positive(std::string_view key) const;
  double non_negative_or(std::string_view key, double fallback) const;
  long long integer(std::string_view key) const;
  long long integer_or(std::string_view key, long long fallback) const;
  // An integer in [lo, hi] (the range checked before any narrowing cast), or `fallback`.
  long long integer_in(std::string_view key, long long fallback, long long lo, long long hi) const;
  std::string string(std::string_view key) const;
  std::string string_or(std::string_view key, std::string fallback) const;
  bool boolean_or(std::string_view key, bool fallback) const;
  JsonObject object(std::string_view key) const;
  std::optional<JsonObject> optional_object(std::string_view key) const;
  // The array at `key`; each element's `where` is "key[i]".
  const nlohmann::json& array(std::string_view key) const;
  JsonObject element(std::string_view key, std::size_t i) const;

 private:
  const nlohmann::json& at(std::string_view key) const;
  const nlohmann::json& j_;
  std::string where_;
};

}  // namespace furrow
