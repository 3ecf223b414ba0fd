add_executable(furrow_app_tests test_cli.cpp)
target_include_directories(furrow_app_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_app_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FURROW_EXE="$<TARGET_FILE:furrow>")
target_link_libraries(furrow_app_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
add_dependencies(furrow_app_tests furrow)
gtest_discover_tests(furrow_app_tests PROPERTIES LABELS integration)
