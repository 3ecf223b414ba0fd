# The pass's result file, apart from both the engine and the study, so that the report reads
# results without linking the DEM.
add_library(furrow_sim_result STATIC src/pass_result.cpp src/pass_summary.cpp src/strength_trial.cpp src/result_check.cpp)
add_library(furrow::sim_result ALIAS furrow_sim_result)
target_include_directories(furrow_sim_result PUBLIC include)
target_link_libraries(furrow_sim_result PUBLIC furrow_h5 PRIVATE furrow_analysis furrow_warnings)
