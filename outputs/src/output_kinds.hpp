#pragma once
// Each output's two entries in the table of registry.cpp: the check of its config section
// (as the config file is read) and the making of it (as the daemon starts).
#include <memory>

#include "furrow/outputs/output.hpp"

namespace furrow {
class JsonObject;
}

namespace furrow::outputs::detail {

void check_mqtt_output(const JsonObject& section);
std::unique_ptr<Output> make_mqtt_output(const JsonObject& section);
void check_influx_output(const JsonObject& section);
std::unique_ptr<Output> make_influx_output(const JsonObject& section);

}  // namespace furrow::outputs::detail
