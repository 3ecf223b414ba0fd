#pragma once
// The outputs by the name the daemon's config gives their sections ("mqtt", "influxdb";
// docs/config.md, "Outputs"). A new output is one file in outputs/src/ (its Output, its config
// reader and its make_*_output()) and one line in the table of outputs/src/registry.cpp.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/outputs/output.hpp"

namespace furrow::outputs {

// The names, in the table's order.
const std::vector<std::string_view>& output_names();
bool is_output(std::string_view name);

// Reads an output's section as the config file is read, and throws furrow::Error naming
// `where`.NAME and the field for what is wrong; opens nothing and reads no other file.
void check_output(const std::string& name, const nlohmann::json& section, const std::string& where = "config");

// Makes the output from its section when the daemon starts: what it needs from elsewhere (a
// token file) is read now, and an error names it. Its thread starts sending at once.
std::unique_ptr<Output> make_output(const std::string& name, const nlohmann::json& section,
                                    const std::string& where = "config");

}  // namespace furrow::outputs
