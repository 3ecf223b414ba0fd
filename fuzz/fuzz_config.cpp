// Arbitrary text as `furrow serve`'s config file: parsed as the command line reads it
// (parse_json_text, then ServeConfig::from_json). A config it accepts must write itself back
// and read back the same.
#include <cstdint>
#include <string>

#include "config_files.hpp"
#include "furrow/common/json_file.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto cfg = furrow::app::ServeConfig::from_json(furrow::parse_json_text(text, "serve.json"), "serve.json");
    auto j = cfg.to_json();
    if (cfg.http.token) j["http"]["token"] = *cfg.http.token;  // to_json masks it
    const auto again = furrow::app::ServeConfig::from_json(j, "round trip");
    if (again.to_json() != cfg.to_json()) furrow::fuzz::fail("config round trip differs");
  } catch (const furrow::Error&) {
  }
  return 0;
}
