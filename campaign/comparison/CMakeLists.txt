# The study's comparison of field and simulation: which depths, the field's statistics, the
# simulation at a depth (its job summary typed, furrow/sim_result/pass_summary.hpp), the calibrated
# soil's trials and laboratory records, the tine theory, the study summary and a sweep's grid.
# Data only: web/ renders it (pages, JSON, CSV) and maps its errors to statuses; the job runners
# (furrow_campaign) use it too. No engine: it reads results through furrow_sim_result.
add_library(furrow_comparison STATIC src/field_runs.cpp src/simulation.cpp src/soil_records.cpp src/study_summary.cpp
            src/sweep_grid.cpp)
add_library(furrow::comparison ALIAS furrow_comparison)
target_include_directories(furrow_comparison PUBLIC include)
target_link_libraries(furrow_comparison PUBLIC furrow_jobs furrow_store furrow_sim_result furrow_analysis furrow_common
  nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
