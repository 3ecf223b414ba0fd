# Bytes -> frames -> newtons -> draft. Depends only on common and nlohmann-json, so the
# fuzz build (clang) can take it alone.

# The shipped layout, calibration and geometry files are compiled in as the defaults, so
# the binary and the docs can never disagree about them.
set(FURROW_EMBED_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_defaults.cpp)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/layouts/default.json FURROW_LAYOUT_JSON)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/config/calibration-default.json FURROW_CALIBRATION_JSON)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/config/geometry-default.json FURROW_GEOMETRY_JSON)
configure_file(src/embedded_defaults.cpp.in ${FURROW_EMBED_CPP} @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  layouts/default.json config/calibration-default.json config/geometry-default.json)

add_library(furrow_decoder STATIC
  src/crc.cpp src/frame_layout.cpp src/frame_decoder.cpp src/calibration.cpp src/hitch.cpp
  src/frame_encoder.cpp src/sample.cpp src/pipeline.cpp src/builtins.cpp ${FURROW_EMBED_CPP})
add_library(furrow::decoder ALIAS furrow_decoder)
target_include_directories(furrow_decoder PUBLIC include PRIVATE src)
target_link_libraries(furrow_decoder PUBLIC furrow_common nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
