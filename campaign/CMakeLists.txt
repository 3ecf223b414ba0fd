add_subdirectory(comparison)

# What the study does with field runs and jobs: what follows what (follow_ups.cpp: a finished
# run's queued work, a calibrated model's), the job runner with its table of job kinds
# (sim_runner.cpp: a pass, a calibration or a soil test, its files, resuming), the soil
# calibration against the field runs (soil_calibration.cpp), the replica passes, side by side
# when the cores allow (replicas.cpp), the soil
# laboratory as the terminal and the queue run it (soil_lab.cpp), the logged worker that
# `furrow worker` and `furrow serve` run (sim_worker.cpp), and the Slurm executor
# (slurm_executor.cpp, with its own config, the daemon's "executor"). The comparison of field and simulation is comparison/ (furrow_comparison).
add_library(furrow_campaign STATIC src/follow_ups.cpp src/study_config.cpp src/sim_runner.cpp src/soil_calibration.cpp src/replicas.cpp src/soil_lab.cpp src/sim_worker.cpp
            src/slurm_executor.cpp)
add_library(furrow::campaign ALIAS furrow_campaign)
target_include_directories(furrow_campaign PUBLIC include)
# web: the soil laboratory's SVG curves (svg_chart) and the worker's jobs over HTTP (job_client).
target_link_libraries(furrow_campaign PUBLIC furrow_comparison furrow_jobs furrow_simlink furrow_store furrow_common
  nlohmann_json::nlohmann_json Threads::Threads PRIVATE furrow_web furrow_sim_result furrow_analysis furrow_warnings)
