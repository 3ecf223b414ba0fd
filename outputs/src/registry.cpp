// The output table: a new output is one file with its check_*_output() and make_*_output(),
// declared in output_kinds.hpp, and one line in kOutputs.
#include "furrow/outputs/registry.hpp"

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "output_kinds.hpp"

namespace furrow::outputs {
namespace {

struct Kind {
  std::string_view name;
  void (*check)(const JsonObject&);
  std::unique_ptr<Output> (*make)(const JsonObject&);
};
constexpr Kind kOutputs[] = {
    {"mqtt", detail::check_mqtt_output, detail::make_mqtt_output},
    {"influxdb", detail::check_influx_output, detail::make_influx_output},
};

const Kind& kind(const std::string& name) {
  for (const auto& k : kOutputs)
    if (k.name == name) return k;
  std::string known;
  for (const auto& k : kOutputs) known += (known.empty() ? "" : ", ") + std::string(k.name);
  throw Error("unknown output '" + name + "' (known: " + known + ")");
}

}  // namespace

const std::vector<std::string_view>& output_names() {
  static const std::vector<std::string_view> names = [] {
    std::vector<std::string_view> v;
    for (const auto& k : kOutputs) v.push_back(k.name);
    return v;
  }();
  return names;
}

bool is_output(std::string_view name) {
  for (const auto& k : kOutputs)
    if (k.name == name) return true;
  return false;
}

void check_output(const std::string& name, const nlohmann::json& section, const std::string& where) {
  const auto& k = kind(name);
  k.check(JsonObject(section, where + "." + name));
}

std::unique_ptr<Output> make_output(const std::string& name, const nlohmann::json& section, const std::string& where) {
  const auto& k = kind(name);
  return k.make(JsonObject(section, where + "." + name));
}

}  // namespace furrow::outputs
