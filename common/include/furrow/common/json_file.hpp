#pragma once
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"

namespace furrow {

// Reads and parses a JSON file; errors name the file and the parse position.
nlohmann::json read_json_file(const std::filesystem::path& path);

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

  // Throws unless every key is one of `allowed`.
  void only(std::initializer_list<std::string_view> allowed) const;

  [[noreturn]] void fail(std::string_view key, const std::string& what) const;

  double number(std::string_view key) const;
  double number_or(std::string_view key, double fallback) const;
  long long integer(std::string_view key) const;
  long long integer_or(std::string_view key, long long fallback) const;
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
