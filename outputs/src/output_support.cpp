#include "output_support.hpp"

#include <cstdio>
#include <string_view>

#include "furrow/common/error.hpp"
#include "furrow/common/journal_level.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/common/secret.hpp"

namespace furrow::outputs::detail {

std::optional<std::string> read_output_secret(const std::string& file, const std::string& credential, const char* env,
                                              const std::string& what) {
  if (!file.empty()) return read_secret(file, nullptr, what);
  if (auto c = read_credential(credential, what)) return c;
  return read_secret("", env, what);
}

namespace {

// The tags furrow writes itself (and InfluxDB's own "time"): a static tag of that name would
// replace or duplicate one of them.
constexpr std::string_view kOwnTags[] = {"run", "depth_mm", "repeat", "name", "kind", "time"};

// What a tag's key or value may not hold, or empty.
std::string bad_tag_text(const std::string& s) {
  if (s.empty()) return "is empty (InfluxDB takes no empty tag key or value)";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return "holds a control character";
    if (c == '\\') return "holds a backslash, which line protocol cannot always write unambiguously";
  }
  return "";
}

}  // namespace

StaticTags read_static_tags(const JsonObject& section) {
  StaticTags out;
  const auto tags = section.optional_object("tags");
  if (!tags) return out;
  for (const auto& [key, value] : tags->raw().items()) {
    if (const auto bad = bad_tag_text(key); !bad.empty()) tags->fail(key, "the key " + bad);
    if (key.front() == '_') tags->fail(key, "keys starting with '_' are InfluxDB's own");
    for (const auto own : kOwnTags)
      if (key == own) tags->fail(key, "is a tag furrow writes itself; choose another key");
    const std::string v = tags->string(key);
    if (const auto bad = bad_tag_text(v); !bad.empty()) tags->fail(key, "the value " + bad);
    out.emplace_back(key, v);
  }
  return out;  // nlohmann's objects iterate in key order: the lines' tags are sorted, as InfluxDB prefers
}

void refuse_inline_secret(const JsonObject& section, const char* key, const std::string& instead) {
  if (section.has(key)) section.fail(key, "is not read from the config file (it is often world-readable); " + instead);
}

void log_change(const char* output, std::string& logged, const std::string& now, const std::string& recovered) {
  if (now == logged) return;
  if (now.empty()) {
    if (!recovered.empty()) std::fprintf(stderr, "furrow serve: %s: %s\n", output, recovered.c_str());
  } else {
    std::fprintf(stderr, "%sfurrow serve: %s: %s\n", journal_prefix(4), output, now.c_str());
  }
  logged = now;
}

}  // namespace furrow::outputs::detail
