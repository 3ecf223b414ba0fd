# The DEM engine: particle state, contact and bond laws, walls and meshes, the step, scenes,
# checkpoints and snapshots. Links no other furrow room but common and the HDF5 wrapper.
add_library(furrow_dem STATIC
  src/geometry.cpp
  src/materials.cpp
  src/world.cpp
  src/neighbours.cpp
  src/bond_set.cpp
  src/boundaries.cpp
  src/resting.cpp
  src/active_window.cpp
  src/forces.cpp
  src/bond_lanes.cpp
  src/checkpoint.cpp
  src/parallel_bond.cpp
  src/scene.cpp
  src/run.cpp)
add_library(furrow::dem ALIAS furrow_dem)
# The bond lane kernels must round exactly like the scalar code: no fused multiply-add. On x86-64
# a 4-lane AVX kernel is built too (in its own file, with -mavx) and picked at run time.
set_source_files_properties(src/bond_lanes.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  target_sources(furrow_dem PRIVATE src/bond_lanes_avx.cpp)
  set_source_files_properties(src/bond_lanes_avx.cpp PROPERTIES COMPILE_OPTIONS "-mavx;-ffp-contract=off")
  target_compile_definitions(furrow_dem PRIVATE FURROW_BOND_LANES_AVX=1)
endif()
target_include_directories(furrow_dem PUBLIC include)
target_link_libraries(furrow_dem PUBLIC furrow_common furrow_h5 OpenMP::OpenMP_CXX PRIVATE furrow_warnings)
