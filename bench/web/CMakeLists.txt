# Page generation of the web report (Google Benchmark).
add_executable(bench_report bench_report.cpp)
target_include_directories(bench_report PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(bench_report PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 benchmark::benchmark furrow_warnings)
