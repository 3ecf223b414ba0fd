# The study's simulation on the engine: soil beds built and cached, the arc subsoiler, the
# presets (../presets), one pass with its draft curve and steady state, and the result file
# that the worker writes and the report reads.
add_library(furrow_simlink STATIC
  src/soil_bed.cpp
  src/soil_band.cpp
  src/subsoiler_tool.cpp
  src/subsoiler_sim.cpp
  src/calibration.cpp
  src/sphere_cloud.cpp
  src/soil_test.cpp
  src/shear_box.cpp)
add_library(furrow::simlink ALIAS furrow_simlink)
target_include_directories(furrow_simlink PUBLIC include)
target_compile_definitions(furrow_simlink PRIVATE FURROW_PRESET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../presets")
target_link_libraries(furrow_simlink PUBLIC furrow_dem furrow_sim_result furrow_analysis furrow_h5 PRIVATE furrow_warnings)
