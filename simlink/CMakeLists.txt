# simlink: the DEM core (bonded spheres, walls, moving triangle meshes) and its scene files.
add_library(furrow_simlink STATIC
  src/geometry.cpp
  src/world.cpp
  src/checkpoint.cpp
  src/scene.cpp
  src/run.cpp)
add_library(furrow::simlink ALIAS furrow_simlink)
target_include_directories(furrow_simlink PUBLIC include)
target_link_libraries(furrow_simlink
  PUBLIC furrow_common furrow_h5 OpenMP::OpenMP_CXX
  PRIVATE furrow_warnings)
