add_executable(furrow_fieldlog_tests test_config.cpp test_http.cpp test_hostile_http.cpp test_import_csv.cpp test_replay.cpp)
# test_config.cpp: the daemon's config as app/ composes it (app/config_files.hpp).
target_include_directories(furrow_fieldlog_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/app)
target_compile_definitions(furrow_fieldlog_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(furrow_fieldlog_tests PRIVATE furrow_campaign furrow_outputs furrow_web furrow_fieldlog GTest::gtest_main)
gtest_discover_tests(furrow_fieldlog_tests PROPERTIES LABELS unit)
