# simlink: the DEM core (bonded spheres, walls, moving triangle meshes), its scene files, and the
# study's simulation (soil beds, the subsoiler, presets in presets/).
add_library(furrow_simlink STATIC
  src/geometry.cpp
  src/world.cpp
  src/checkpoint.cpp
  src/scene.cpp
  src/run.cpp
  src/soil_bed.cpp
  src/subsoiler_tool.cpp
  src/subsoiler_sim.cpp)
add_library(furrow::simlink ALIAS furrow_simlink)
target_include_directories(furrow_simlink PUBLIC include)
target_compile_definitions(furrow_simlink PRIVATE FURROW_PRESET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/presets")
target_link_libraries(furrow_simlink
  PUBLIC furrow_common furrow_h5 OpenMP::OpenMP_CXX
  PRIVATE furrow_decoder furrow_warnings)
