# The HDF5 wrapper, a room of its own (h5::File, h5::Group; the structure and size rules every
# read-mode file is checked by): the store's exports, the engine's checkpoints and beds, and the
# result files use it without pulling in SQLite or each other.
add_library(furrow_h5 STATIC src/h5.cpp)
add_library(furrow::h5 ALIAS furrow_h5)
target_include_directories(furrow_h5 PUBLIC include ${HDF5_INCLUDE_DIRS})
target_link_libraries(furrow_h5 PUBLIC furrow_common ${HDF5_C_LIBRARIES} PRIVATE furrow_warnings)
target_compile_definitions(furrow_h5 PUBLIC ${HDF5_DEFINITIONS})
