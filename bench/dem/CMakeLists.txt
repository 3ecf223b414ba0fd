# DEM throughput: a small timed program (bench/dem/RESULTS.md has the figures and commands).
add_executable(furrow_dem_bench dem_bench.cpp)
target_link_libraries(furrow_dem_bench PRIVATE furrow_simlink furrow_h5 furrow_warnings)
