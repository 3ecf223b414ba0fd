add_executable(furrow_decoder_tests
  test_crc.cpp test_layout.cpp test_frame_decoder.cpp test_calibration.cpp test_hitch.cpp)
target_include_directories(furrow_decoder_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_decoder_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(furrow_decoder_tests PRIVATE furrow_decoder furrow_daq GTest::gtest_main furrow_warnings)
gtest_discover_tests(furrow_decoder_tests PROPERTIES LABELS unit)
