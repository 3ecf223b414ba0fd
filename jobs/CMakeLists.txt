# The simulation job queue (SQLite) and its worker.
add_library(furrow_jobs STATIC src/job_queue.cpp src/worker.cpp src/sweep.cpp src/job_files.cpp)
add_library(furrow::jobs ALIAS furrow_jobs)
target_include_directories(furrow_jobs PUBLIC include)
target_link_libraries(furrow_jobs PUBLIC furrow_store PRIVATE furrow_warnings)
