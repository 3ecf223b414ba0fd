# Outputs: sinks that send what the field logger committed, its run events and its decode
# counters to the tools a lab already runs (an MQTT broker, InfluxDB), each with its own bounded
# queue, so that a slow or absent one never holds up the logging (docs/config.md, "Outputs").
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBMOSQUITTO REQUIRED IMPORTED_TARGET GLOBAL libmosquitto)
add_library(furrow_outputs STATIC src/registry.cpp src/output_support.cpp src/mqtt_sink.cpp src/influx_sink.cpp)
add_library(furrow::outputs ALIAS furrow_outputs)
target_include_directories(furrow_outputs PUBLIC include PRIVATE src)
target_link_libraries(furrow_outputs PUBLIC furrow_decoder nlohmann_json::nlohmann_json PRIVATE PkgConfig::LIBMOSQUITTO
  Boost::headers Threads::Threads furrow_common furrow_warnings)
