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
