# simlink tests: closed-form checks of the contact and bond models, geometry, scenes, restart.
add_executable(furrow_simlink_tests
  test_contact.cpp
  test_cohesion.cpp
  test_soil_band.cpp
  test_bond.cpp
  test_bond_lanes.cpp
  test_particle_order.cpp
  test_geometry.cpp
  test_scene.cpp
  test_limits.cpp
  test_calibration.cpp
  test_resting.cpp
  test_active_window.cpp
  test_settle_progress.cpp)
target_link_libraries(furrow_simlink_tests PRIVATE furrow_simlink furrow_h5 GTest::gtest_main furrow_warnings)
# The bond lane kernels are internal (simlink/engine/src); their test reads the header from there.
target_include_directories(furrow_simlink_tests PRIVATE ${PROJECT_SOURCE_DIR}/simlink/engine/src)
target_compile_definitions(furrow_simlink_tests PRIVATE
  FURROW_SIMLINK_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/../../simlink/scenes" FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(furrow_simlink_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The study's simulation with the `test` preset: every test of one run shares one bed cache, so
# the bed is built once (about 20 s) and each pass takes seconds.
add_executable(furrow_subsoiler_tests test_subsoiler.cpp)
target_link_libraries(furrow_subsoiler_tests PRIVATE furrow_simlink furrow_h5 GTest::gtest_main furrow_warnings)
target_compile_definitions(furrow_subsoiler_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# One test builds the bed first (a ctest fixture, so that parallel tests do not all settle it at
# once); the worker integration tests (tests/jobs) use the same cache.
set(FURROW_TEST_BED_CACHE "${CMAKE_BINARY_DIR}/test-bed-cache")
add_test(NAME SoilBed.BuildTheTestPresetBed
  COMMAND furrow_subsoiler_tests --gtest_filter=SoilBed.SecondBuildIsACacheHitWithTheSameSpheres)
# One thread each (OMP_NUM_THREADS set to 1), no `dem` lock: every bed and pass here is below the
# engine's team threshold of 2048 spheres, so two of these on two cores are two single-threaded
# processes, not two OpenMP teams waiting on each other (what the lock of the tests that run
# teams or several processes, tests/jobs, is for).
set_tests_properties(SoilBed.BuildTheTestPresetBed PROPERTIES LABELS integration FIXTURES_SETUP test_bed
  ENVIRONMENT "FURROW_BED_CACHE=${FURROW_TEST_BED_CACHE}" ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1" TIMEOUT 900)
# (DISCOVERY_TIMEOUT is gtest_discover_tests' own keyword: it goes before PROPERTIES, or it
# ends the property list and drops what follows.)
gtest_discover_tests(furrow_subsoiler_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration
  FIXTURES_REQUIRED test_bed ENVIRONMENT "FURROW_BED_CACHE=${FURROW_TEST_BED_CACHE}"
  ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1" TIMEOUT 900)

# The issue's depth check on the `quick` preset: minutes, not seconds, so it is labelled `study`
# and left out of the release test preset (and so of CI); `ctest --preset study` runs it.
add_executable(furrow_study_tests test_study_quick.cpp)
target_link_libraries(furrow_study_tests PRIVATE furrow_simlink furrow_h5 GTest::gtest_main furrow_warnings)
gtest_discover_tests(furrow_study_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS study TIMEOUT 1800 RESOURCE_LOCK dem)

# End-to-end tests of `furrow dem run` (need the furrow binary).
if(TARGET furrow)
  add_executable(furrow_simlink_cli_tests test_cli.cpp)
  target_link_libraries(furrow_simlink_cli_tests PRIVATE furrow_simlink GTest::gtest_main furrow_warnings)
  target_compile_definitions(furrow_simlink_cli_tests PRIVATE
    FURROW_EXE="$<TARGET_FILE:furrow>"
    FURROW_SIMLINK_SCENES="${CMAKE_CURRENT_SOURCE_DIR}/../../simlink/scenes")
  add_dependencies(furrow_simlink_cli_tests furrow)
  gtest_discover_tests(furrow_simlink_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration)
endif()

# The virtual soil laboratory (docs/soil-tests.md): Mohr-Coulomb fits and small triaxial cells.
add_executable(furrow_soil_lab_tests test_soil_lab.cpp)
target_link_libraries(furrow_soil_lab_tests PRIVATE furrow_simlink GTest::gtest_main furrow_warnings)
target_compile_definitions(furrow_soil_lab_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Its specimens (700-1000 spheres) are below the engine's threshold for an OpenMP team (2048),
# so each test is one thread: no `dem` lock, it runs beside the DEM tests that hold it.
gtest_discover_tests(furrow_soil_lab_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS integration TIMEOUT 900
  ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1")
