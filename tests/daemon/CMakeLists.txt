add_executable(furrow_daemon_tests test_daemon.cpp test_hostile.cpp test_hostile_results.cpp test_systemd.cpp test_mqtt.cpp test_influx.cpp test_run_cli.cpp test_live.cpp)
# The service unit's command line, credentials and link errors (packaging/furrow.service).
target_sources(furrow_daemon_tests PRIVATE test_service_unit.cpp)
target_include_directories(furrow_daemon_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_daemon_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FURROW_EXE="$<TARGET_FILE:furrow>")
target_link_libraries(furrow_daemon_tests PRIVATE furrow_web furrow_daq furrow_store furrow_sim_result furrow_analysis GTest::gtest_main PkgConfig::LIBMOSQUITTO)
add_dependencies(furrow_daemon_tests furrow)
gtest_discover_tests(furrow_daemon_tests PROPERTIES LABELS integration)
