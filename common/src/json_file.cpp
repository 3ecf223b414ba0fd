#include "furrow/common/json_file.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <vector>

#include "furrow/common/text.hpp"

namespace furrow {

std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path.string() + ": read failed");
  return ss.str();
}

namespace {

// Where the parser is, as a field path ("b.c[2].d"), kept from the parse callback's events so
// that an error the parser raises between events can name the field it was reading.
class FieldPath {
 public:
  explicit FieldPath(int max_depth) : max_depth_(max_depth) {}

  bool on_event(int depth, nlohmann::json::parse_event_t ev, const nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    const auto d = static_cast<std::size_t>(depth);
    switch (ev) {
      case E::object_start:
      case E::array_start:
        if (d > 0 && d <= levels_.size() && levels_[d - 1].array) ++levels_[d - 1].index;
        if (depth >= max_depth_) {
          nested_too_deep_ = true;
          throw Error("nested deeper than " + std::to_string(max_depth_) + " levels");
        }
        levels_.resize(d);
        levels_.push_back({ev == E::array_start, {}, -1});
        break;
      case E::key:
        if (d > 0 && d <= levels_.size()) levels_[d - 1].key = parsed.get<std::string>();
        break;
      case E::value:
        if (d > 0 && d <= levels_.size() && levels_[d - 1].array) ++levels_[d - 1].index;
        break;
      case E::object_end:
      case E::array_end:
        levels_.resize(std::min(levels_.size(), d));
        break;
    }
    return true;
  }

  // The field being read: an object's last key, or an array's next element.
  std::string describe() const {
    std::string s;
    for (std::size_t i = 0; i < levels_.size(); ++i) {
      const auto& l = levels_[i];
      if (l.array) {
        const bool last = i + 1 == levels_.size();
        s += "[" + std::to_string(last ? l.index + 1 : l.index) + "]";
      } else if (!l.key.empty()) {
        if (!s.empty()) s += '.';
        s += l.key;
      }
    }
    return s.empty() ? "the top level" : "field '" + to_valid_utf8(s) + "'";
  }
  bool nested_too_deep() const { return nested_too_deep_; }

 private:
  struct Level {
    bool array;
    std::string key;
    long long index;
  };
  int max_depth_;
  std::vector<Level> levels_;
  bool nested_too_deep_ = false;
};

// A value as JSON for an error message, cut short: the message names the field, it need not
// repeat a megabyte of it.
std::string brief(const nlohmann::json& v) {
  std::string s = dump_json(v);
  if (s.size() > 80) s = to_valid_utf8(s.substr(0, 77)) + "...";
  return s;
}

std::size_t line_of(std::string_view text, std::size_t byte) {
  // `byte` is the parser's 1-based offset of the failure.
  std::size_t line = 1;
  for (std::size_t i = 0; i + 1 < byte && i < text.size(); ++i)
    if (text[i] == '\n') ++line;
  return line;
}

}  // namespace

nlohmann::json parse_json_text(std::string_view text, const std::string& where, int max_depth) {
  FieldPath path(max_depth);
  try {
    return nlohmann::json::parse(
        text, [&path](int depth, nlohmann::json::parse_event_t ev, nlohmann::json& parsed) {
          return path.on_event(depth, ev, parsed);
        });
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(where + ":" + std::to_string(line_of(text, e.byte)) + ": invalid JSON: " + to_valid_utf8(e.what()));
  } catch (const nlohmann::json::out_of_range& e) {
    // 406: a number that overflows a double; the parser has no position for it, the path has.
    throw Error(where + ": " + path.describe() + ": " + to_valid_utf8(e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": invalid JSON: " + to_valid_utf8(e.what()));
  } catch (const Error& e) {
    if (path.nested_too_deep()) throw Error(where + ": invalid JSON: " + e.what());
    throw;
  }
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  return parse_json_text(read_text_file(path), path.string());
}

std::string dump_json(const nlohmann::json& j, int indent) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

JsonObject::JsonObject(const nlohmann::json& j, std::string where) : j_(j), where_(std::move(where)) {
  if (!j_.is_object()) throw Error(where_ + ": expected a JSON object");
}

bool JsonObject::has(std::string_view key) const { return j_.contains(std::string(key)); }

void JsonObject::only(std::initializer_list<std::string_view> allowed) const {
  only(std::vector<std::string_view>(allowed));
}

void JsonObject::only(const std::vector<std::string_view>& allowed) const {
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
  if (!v.is_number()) fail(key, "expected a number, got " + brief(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "not a finite number");
  return d;
}
double JsonObject::number_or(std::string_view key, double fallback) const {
  return has(key) ? number(key) : fallback;
}
double JsonObject::positive(std::string_view key) const {
  const double v = number(key);
  if (!(v > 0)) fail(key, "must be > 0, got " + std::to_string(v));
  return v;
}
double JsonObject::non_negative_or(std::string_view key, double fallback) const {
  const double v = number_or(key, fallback);
  if (v < 0) fail(key, "must be >= 0, got " + std::to_string(v));
  return v;
}
long long JsonObject::integer(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_number_integer()) fail(key, "expected an integer, got " + brief(v));
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
    fail(key, brief(v) + " is too large");
  return v.get<long long>();
}
long long JsonObject::integer_or(std::string_view key, long long fallback) const {
  return has(key) ? integer(key) : fallback;
}
long long JsonObject::integer_in(std::string_view key, long long fallback, long long lo, long long hi) const {
  if (!has(key)) return fallback;
  const auto& v = at(key);
  // A whole number too big for 64 bits arrives as unsigned or as a double: out of range too.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
    fail(key, brief(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  const long long x = integer(key);
  if (x < lo || x > hi) fail(key, std::to_string(x) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  return x;
}

std::string JsonObject::string(std::string_view key) const {
  const auto& v = at(key);
  if (!v.is_string()) fail(key, "expected a string, got " + brief(v));
  return v.get<std::string>();
}
std::string JsonObject::string_or(std::string_view key, std::string fallback) const {
  return has(key) ? string(key) : fallback;
}
bool JsonObject::boolean_or(std::string_view key, bool fallback) const {
  if (!has(key)) return fallback;
  const auto& v = at(key);
  if (!v.is_boolean()) fail(key, "expected true or false, got " + brief(v));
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
  if (!v.is_array()) fail(key, "expected an array, got " + brief(v));
  return v;
}
JsonObject JsonObject::element(std::string_view key, std::size_t i) const {
  const auto& arr = array(key);
  if (i >= arr.size()) fail(key, "index " + std::to_string(i) + " out of range");
  return JsonObject(arr[i], where_ + "." + std::string(key) + "[" + std::to_string(i) + "]");
}

}  // namespace furrow
