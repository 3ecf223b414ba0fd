#include "furrow/common/json_file.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace furrow {

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path.string() + ": read failed");
  return ss.str();
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is the 1-based offset of the failure; turn it into a line number.
    std::size_t line = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i)
      if (text[i] == '\n') ++line;
    throw Error(path.string() + ":" + std::to_string(line) + ": invalid JSON: " + e.what());
  }
}

JsonObject::JsonObject(const nlohmann::json& j, std::string where) : j_(j), where_(std::move(where)) {
  if (!j_.is_object()) throw Error(where_ + ": expected a JSON object");
}

bool JsonObject::has(std::string_view key) const { return j_.contains(std::string(key)); }

void JsonObject::only(std::initializer_list<std::string_view> allowed) const {
  for (const auto& [k, v] : j_.items()) {
    bool ok = false;
    for (auto a : allowed) ok = ok || (a == k);
    if (!ok) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw Error(where_ + ": unknown key '" + k + "' (expected one of: " + list + ")");
    }
  }
}

void JsonObject::fail(std::string_view key, const std::string& what) const {
  throw Error(where_ + ": field '" + std::string(key) + "': " + what);
}

const nlohmann::json& JsonObject::at(std::string_view key) const {
  auto it = j_.find(std::string(key));
  if (it == j_.end()) fail(key, "missing");
  return *it;
}

double JsonObject::number(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_number()) fail(key, "expected a number, got " + v.dump());
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "not a finite number");
  return d;
}
double JsonObject::number_or(std::string_view key, double fallback) const {
  return has(key) ? number(key) : fallback;
}
long long JsonObject::integer(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_number_integer()) fail(key, "expected an integer, got " + v.dump());
  return v.get<long long>();
}
long long JsonObject::integer_or(std::string_view key, long long fallback) const {
  return has(key) ? integer(key) : fallback;
}
std::string JsonObject::string(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}
std::string JsonObject::string_or(std::string_view key, std::string fallback) const {
  return has(key) ? string(key) : fallback;
}
bool JsonObject::boolean_or(std::string_view key, bool fallback) const {
  if (!has(key)) return fallback;
  const auto& v = at(key);
  if (!v.is_boolean()) fail(key, "expected true or false, got " + v.dump());
  return v.get<bool>();
}
JsonObject JsonObject::object(std::string_view key) const {
  return JsonObject(at(key), where_ + "." + std::string(key));
}
std::optional<JsonObject> JsonObject::optional_object(std::string_view key) const {
  if (!has(key)) return std::nullopt;
  return object(key);
}
const nlohmann::json& JsonObject::array(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_array()) fail(key, "expected an array, got " + v.dump());
  return v;
}
JsonObject JsonObject::element(std::string_view key, std::size_t i) const {
  const auto& arr = array(key);
  if (i >= arr.size()) fail(key, "index " + std::to_string(i) + " out of range");
  return JsonObject(arr[i], where_ + "." + std::string(key) + "[" + std::to_string(i) + "]");
}

}  // namespace furrow
