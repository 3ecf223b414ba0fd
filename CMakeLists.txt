cmake_minimum_required(VERSION 3.25)
project(furrow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(FURROW_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FURROW_FUZZ "Also build the libFuzzer targets, with the libraries instrumented for them (needs clang)" OFF)
option(FURROW_BUILD_TESTS "Build the test suite" ON)
option(FURROW_BUILD_BENCH "Build the benchmarks" ON)

# Warnings for our own targets only.
add_library(furrow_warnings INTERFACE)
target_compile_options(furrow_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

if(FURROW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(SQLite3 REQUIRED)
# No Eigen: its two candidate uses are a 3x3 solve (the hitch statics, Cramer's rule with a
# coplanarity check, decoder/src/hitch.cpp) and two-parameter least squares (the Mohr-Coulomb
# and steady-state fits), each a few lines in closed form, so it would only add a dependency.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

find_package(CLI11 REQUIRED)

add_subdirectory(common)
add_subdirectory(analysis)
add_subdirectory(h5)
add_subdirectory(decoder)
add_subdirectory(store)
add_subdirectory(daq)
add_subdirectory(outputs)
add_subdirectory(fieldlog)
add_subdirectory(jobs)
add_subdirectory(simlink)
add_subdirectory(web)
add_subdirectory(campaign)
add_subdirectory(app)
if(FURROW_FUZZ)
  add_subdirectory(fuzz)
endif()

if(FURROW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(FURROW_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- install and package: `cmake --install BUILD [--prefix P]`, `cpack -G DEB` in BUILD.
# The binary finds its presets in <prefix>/share/furrow/presets (simlink preset_dir()); web
# assets and the default calibration are compiled in.
include(GNUInstallDirs)
install(TARGETS furrow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY simlink/presets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furrow/presets FILES_MATCHING PATTERN "*.json")
install(DIRECTORY simlink/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/furrow/scenes)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} PATTERN "furrow.1" EXCLUDE)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES docs/furrow.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
# The systemd unit (lib/systemd/system is where Debian's packages put theirs).
install(FILES packaging/furrow.service DESTINATION lib/systemd/system)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME furrow)
set(CPACK_PACKAGE_VENDOR "furrow")
set(CPACK_PACKAGE_CONTACT "furrow developers <furrow@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "field draft of tillage tools, logged from the hitch and checked against DEM simulation")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared libraries the binary links (HDF5, SQLite, OpenMP, ...) become Depends, as
# dpkg-shlibdeps finds them: no hand-kept list.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_PACKAGE_INSTALL_DIRECTORY furrow)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
