# Runs and samples in SQLite.
add_library(furrow_store STATIC src/sqlite.cpp src/run_store.cpp src/export.cpp src/soil_models.cpp src/soil_tests.cpp)
add_library(furrow::store ALIAS furrow_store)
target_include_directories(furrow_store PUBLIC include)
target_link_libraries(furrow_store PUBLIC furrow_decoder furrow_h5 SQLite::SQLite3 PRIVATE furrow_analysis furrow_warnings)
