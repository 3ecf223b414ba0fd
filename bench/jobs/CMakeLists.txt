# The job queue's overhead for workers over HTTP (a small timed program).
add_executable(bench_worker_overhead bench_worker_overhead.cpp)
target_link_libraries(bench_worker_overhead PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 furrow_analysis furrow_warnings)
# The tests' valid pass result (tests/support/pass_files.hpp): the daemon checks every upload.
target_include_directories(bench_worker_overhead PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# A job's replicas one after another against side by side (campaign::run_replicas): wall times
# of the same replica set both ways on this machine's cores (docs/calibration.md, "Replicas").
add_executable(bench_replicas bench_replicas.cpp)
target_link_libraries(bench_replicas PRIVATE furrow_campaign furrow_warnings)
