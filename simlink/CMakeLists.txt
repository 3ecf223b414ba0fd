# simlink: the DEM core (bonded spheres, walls, moving triangle meshes), its scene files, and the
# study's simulation (soil beds, the subsoiler, presets in presets/).
add_library(furrow_simlink STATIC
  src/geometry.cpp
  src/world.cpp
  src/bond_lanes.cpp
  src/checkpoint.cpp
  src/scene.cpp
  src/run.cpp
  src/soil_bed.cpp
  src/subsoiler_tool.cpp
  src/subsoiler_sim.cpp)
add_library(furrow::simlink ALIAS furrow_simlink)
# The bond lane kernels must round exactly like the scalar code: no fused multiply-add. On x86-64
# a 4-lane AVX kernel is built too (in its own file, with -mavx) and picked at run time.
set_source_files_properties(src/bond_lanes.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_sources(furrow_simlink PRIVATE src/bond_lanes_avx.cpp)
  set_source_files_properties(src/bond_lanes_avx.cpp PROPERTIES COMPILE_OPTIONS "-mavx;-ffp-contract=off")
  target_compile_definitions(furrow_simlink PRIVATE FURROW_BOND_LANES_AVX=1)
endif()
target_include_directories(furrow_simlink PUBLIC include)
target_compile_definitions(furrow_simlink PRIVATE FURROW_PRESET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/presets")
target_link_libraries(furrow_simlink
  PUBLIC furrow_common furrow_h5 furrow_analysis OpenMP::OpenMP_CXX
  PRIVATE furrow_warnings)
