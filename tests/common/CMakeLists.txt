add_executable(furrow_common_tests test_sandbox.cpp test_secret.cpp)
target_include_directories(furrow_common_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(furrow_common_tests PRIVATE furrow_common furrow_web GTest::gtest_main)
gtest_discover_tests(furrow_common_tests PROPERTIES LABELS unit)
