# The .deb, made once by cpack for the tests that need it (the fixture furrow_deb).
set(FURROW_TEST_DEB_DIR ${CMAKE_BINARY_DIR}/test-deb)
add_test(NAME Install.BuildDeb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build_deb.sh ${CMAKE_BINARY_DIR} ${FURROW_TEST_DEB_DIR})
set_tests_properties(Install.BuildDeb PROPERTIES LABELS integration TIMEOUT 300 FIXTURES_SETUP furrow_deb)

# The installed furrow, away from the source tree: `cmake --install` into a DESTDIR and the .deb,
# each run from another folder with `--version` and a `--preset test` pass (the test bed, below
# the engine's team threshold: one thread, no dem lock).
add_test(NAME Install.DestdirAndDebRunWithoutTheSourceTree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_and_run.sh ${CMAKE_BINARY_DIR} ${PROJECT_VERSION} ${FURROW_TEST_DEB_DIR})
set_tests_properties(Install.DestdirAndDebRunWithoutTheSourceTree PROPERTIES LABELS integration TIMEOUT 900
  FIXTURES_REQUIRED "test_bed;furrow_deb" ENVIRONMENT "FURROW_BED_CACHE=${CMAKE_BINARY_DIR}/test-bed-cache;OMP_NUM_THREADS=1")

# The package as a Debian admin sees it: lintian, conffiles, maintainer scripts, the user and
# group, the unit, the shipped defaults starting a daemon, the group reading its database, and
# the README's Installing commands. No DEM: no dem lock.
add_test(NAME Install.DebPassesLintianAndTheShippedServiceStarts
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_check.sh ${FURROW_TEST_DEB_DIR} ${PROJECT_VERSION} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.DebPassesLintianAndTheShippedServiceStarts PROPERTIES LABELS integration TIMEOUT 300
  FIXTURES_REQUIRED furrow_deb)

# docs/furrow.1: every command and option, the files, the environment; groff clean.
add_test(NAME Install.ManPageNamesEveryCommandOptionFileAndVariable
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/man_page.py $<TARGET_FILE:furrow> ${PROJECT_SOURCE_DIR}/docs/furrow.1 ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.ManPageNamesEveryCommandOptionFileAndVariable PROPERTIES LABELS integration TIMEOUT 60)
