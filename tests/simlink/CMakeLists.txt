# simlink tests: closed-form checks of the contact and bond models, geometry, scenes, restart.
add_executable(furrow_simlink_tests
  test_contact.cpp
  test_bond.cpp
  test_geometry.cpp
  test_scene.cpp)
target_link_libraries(furrow_simlink_tests PRIVATE furrow_simlink furrow_h5 GTest::gtest_main furrow_warnings)
target_compile_definitions(furrow_simlink_tests PRIVATE
  FURROW_SIMLINK_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/../../simlink/scenes")
gtest_discover_tests(furrow_simlink_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The study's simulation with the `test` preset: every test of one run shares one bed cache, so
# the bed is built once (about 20 s) and each pass takes seconds.
add_executable(furrow_subsoiler_tests test_subsoiler.cpp)
target_link_libraries(furrow_subsoiler_tests PRIVATE furrow_simlink furrow_h5 GTest::gtest_main furrow_warnings)
target_compile_definitions(furrow_subsoiler_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(furrow_subsoiler_tests PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60
  ENVIRONMENT "FURROW_BED_CACHE=${CMAKE_BINARY_DIR}/bed-cache")

# End-to-end tests of `furrow dem run` (need the furrow binary).
if(TARGET furrow)
  add_executable(furrow_simlink_cli_tests test_cli.cpp)
  target_link_libraries(furrow_simlink_cli_tests PRIVATE furrow_simlink GTest::gtest_main furrow_warnings)
  target_compile_definitions(furrow_simlink_cli_tests PRIVATE
    FURROW_EXE="$<TARGET_FILE:furrow>"
    FURROW_SIMLINK_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/../../simlink/scenes")
  add_dependencies(furrow_simlink_cli_tests furrow)
  gtest_discover_tests(furrow_simlink_cli_tests PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60)
endif()
