# The job queue's overhead for workers over HTTP (a small timed program).
add_executable(bench_worker_overhead bench_worker_overhead.cpp)
target_link_libraries(bench_worker_overhead PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 furrow_analysis furrow_warnings)
# The tests' valid pass result (tests/support/pass_files.hpp): the daemon checks every upload.
target_include_directories(bench_worker_overhead PRIVATE ${PROJECT_SOURCE_DIR}/tests)
