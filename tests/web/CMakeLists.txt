# The web report: in-process HTTP tests over loopback (unit), and the furrow binary, the
# daemon and a headless chromium (integration).
add_executable(furrow_web_tests test_svg.cpp test_report_http.cpp test_report_text.cpp test_job_client.cpp)
target_include_directories(furrow_web_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_web_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(furrow_web_tests PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 GTest::gtest_main furrow_warnings)
gtest_discover_tests(furrow_web_tests PROPERTIES LABELS unit)

add_executable(furrow_web_integration_tests test_report_cli.cpp test_browser.cpp test_browser_pages.cpp test_browser_live.cpp)
target_include_directories(furrow_web_integration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_web_integration_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FURROW_EXE="$<TARGET_FILE:furrow>" FURROW_ARTIFACT_DIR="${CMAKE_BINARY_DIR}/test-artifacts/web")
target_link_libraries(furrow_web_integration_tests PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 GTest::gtest_main furrow_warnings)
add_dependencies(furrow_web_integration_tests furrow)
gtest_discover_tests(furrow_web_integration_tests PROPERTIES LABELS integration)
