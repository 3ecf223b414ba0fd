# The installed furrow, away from the source tree: `cmake --install` into a DESTDIR and the .deb
# that cpack builds, each run from another folder with `--version` and a `--preset test` pass.
add_test(NAME Install.DestdirAndDebRunWithoutTheSourceTree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_and_run.sh ${CMAKE_BINARY_DIR} ${PROJECT_VERSION})
set_tests_properties(Install.DestdirAndDebRunWithoutTheSourceTree PROPERTIES LABELS integration TIMEOUT 900
  FIXTURES_REQUIRED test_bed ENVIRONMENT "FURROW_BED_CACHE=${CMAKE_BINARY_DIR}/test-bed-cache" RESOURCE_LOCK dem)
