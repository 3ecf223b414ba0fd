file(GLOB FURROW_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(furrow ${FURROW_APP_SOURCES})
# One translation unit per few commands: each command file pulls in CLI11 and nlohmann-json,
# whose inline code costs most of its compile time, so compiling them together saves the
# repeats (CI's budget).
set_target_properties(furrow PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
# systemd's notify protocol for `furrow serve` as a service (service_notify.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_link_libraries(furrow PRIVATE PkgConfig::LIBSYSTEMD)
target_link_libraries(furrow PRIVATE furrow_campaign furrow_outputs furrow_simlink furrow_web furrow_jobs furrow_fieldlog furrow_store furrow_daq furrow_decoder furrow_h5 furrow_common CLI11::CLI11 furrow_warnings)

# `furrow --version`: the version and the commit, refreshed at every build (cmake/write_version.cmake).
set(FURROW_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/furrow_version.hpp)
add_custom_target(furrow_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${FURROW_VERSION_HEADER} -DVERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${FURROW_VERSION_HEADER}
  COMMENT "furrow version header")
add_dependencies(furrow furrow_version)
target_include_directories(furrow PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
