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
# The README and what it links, at the same relative paths (docs/..., ARCHITECTURE.md, ...).
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs PATTERN "furrow.1" EXCLUDE)
install(FILES README.md ARCHITECTURE.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES bench/dem/RESULTS.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/bench/dem)
# The man page and the changelog, compressed as Debian wants them (gzip -n: no name or time in
# the header, so the same input gives the same file). A native package's changelog is
# changelog.gz (lintian: wrong-name-for-changelog-of-native-package), not changelog.Debian.gz.
set(FURROW_GZ_DIR ${CMAKE_BINARY_DIR}/packaging)
add_custom_command(OUTPUT ${FURROW_GZ_DIR}/furrow.1.gz ${FURROW_GZ_DIR}/changelog.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FURROW_GZ_DIR}
  COMMAND sh -c "gzip -9n < '${PROJECT_SOURCE_DIR}/docs/furrow.1' > '${FURROW_GZ_DIR}/furrow.1.gz'"
  COMMAND sh -c "gzip -9n < '${PROJECT_SOURCE_DIR}/packaging/debian/changelog' > '${FURROW_GZ_DIR}/changelog.gz'"
  DEPENDS docs/furrow.1 packaging/debian/changelog VERBATIM)
add_custom_target(furrow_compressed_docs ALL DEPENDS ${FURROW_GZ_DIR}/furrow.1.gz ${FURROW_GZ_DIR}/changelog.gz)
install(FILES ${FURROW_GZ_DIR}/furrow.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${FURROW_GZ_DIR}/changelog.gz packaging/debian/copyright DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The service: the unit (lib/systemd/system, where Debian's packages put theirs), its system
# user (sysusers.d), and its two conffiles in /etc (absolute: /etc whatever the prefix).
install(FILES packaging/furrow.service DESTINATION lib/systemd/system)
install(FILES packaging/sysusers.conf DESTINATION lib/sysusers.d RENAME furrow.conf)
install(FILES packaging/default DESTINATION /etc/default RENAME furrow)
install(FILES packaging/serve.json DESTINATION /etc/furrow)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME furrow)
set(CPACK_PACKAGE_VENDOR "furrow")
# A real list address (lintian refuses localhost); the changelog's entries carry the same.
set(CPACK_PACKAGE_CONTACT "furrow developers <furrow-dev@lists.example.org>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "tillage draft logged from the tractor hitch, checked against DEM")
# The extended description (the summary above is the synopsis line): CPack indents each line
# by a space in the control file, and a line of "." is a paragraph break. Lines up to 80.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "furrow logs the draft force of a tillage tool from the load pins of a
tractor's three-point hitch, over a serial, TCP or UDP link, into an SQLite
database with a raw journal beside it. Each run is compared with a
discrete-element (DEM) simulation of the same tool at the same depth, and
a report shows both.
.
The package holds the furrow command, a systemd service (furrow.service,
run as the furrow system user, its data in /var/lib/furrow), its settings
in /etc/default/furrow and /etc/furrow/serve.json, the simulation presets
and the documentation.")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared libraries the binary links (HDF5, SQLite, OpenMP, ...) become Depends, as
# dpkg-shlibdeps finds them: no hand-kept list. The postinst makes the user with
# systemd-sysusers.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd | systemd-standalone-sysusers | systemd-sysusers")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/packaging/debian/conffiles ${PROJECT_SOURCE_DIR}/packaging/debian/postinst
  ${PROJECT_SOURCE_DIR}/packaging/debian/prerm ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGE_INSTALL_DIRECTORY furrow)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
