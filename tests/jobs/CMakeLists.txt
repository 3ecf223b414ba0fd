add_executable(furrow_jobs_tests test_job_queue.cpp test_worker.cpp)
target_include_directories(furrow_jobs_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(furrow_jobs_tests PRIVATE furrow_jobs GTest::gtest_main Threads::Threads)
gtest_discover_tests(furrow_jobs_tests PROPERTIES LABELS unit)
