# daq: the journal, URI parsing and the file source run in-process (unit); the serial (pty),
# TCP and UDP sources use real ptys and loopback sockets (integration). Every test is bounded
# in time (each waits with a deadline).
add_executable(furrow_daq_tests test_journal.cpp test_source_uri.cpp test_file_source.cpp)
target_include_directories(furrow_daq_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_daq_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(furrow_daq_tests PRIVATE furrow_daq GTest::gtest_main furrow_warnings)
gtest_discover_tests(furrow_daq_tests PROPERTIES LABELS unit TIMEOUT 60)

add_executable(furrow_daq_link_tests test_serial_source.cpp test_net_sources.cpp)
target_include_directories(furrow_daq_link_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_daq_link_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(furrow_daq_link_tests PRIVATE furrow_daq GTest::gtest_main util furrow_warnings)
gtest_discover_tests(furrow_daq_link_tests PROPERTIES LABELS integration TIMEOUT 60)
