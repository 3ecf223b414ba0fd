# Outputs: sinks that send what the field logger committed to the tools a lab already runs
# (an MQTT broker), each with its own bounded queue, so that a slow or absent one never holds up
# the logging (docs/config.md, "mqtt").
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBMOSQUITTO REQUIRED IMPORTED_TARGET GLOBAL libmosquitto)
add_library(furrow_outputs STATIC src/mqtt_sink.cpp)
target_include_directories(furrow_outputs PUBLIC include)
target_link_libraries(furrow_outputs PUBLIC furrow_decoder nlohmann_json::nlohmann_json PRIVATE PkgConfig::LIBMOSQUITTO
  Threads::Threads furrow_warnings)
