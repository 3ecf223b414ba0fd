# libFuzzer targets (clang only), one per reader of outside input: the decoder on arbitrary
# bytes, the layout, config, preset and scene readers on arbitrary text, the CSV import, and
# the daemon's HTTP router on arbitrary requests, and the pass-result validator on arbitrary files. Built in the `asan` preset (FURROW_FUZZ), on
# the same sanitized libraries as the unit tests run there; scripts/test.sh runs each for
# FUZZ_SECONDS.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT FURROW_SANITIZE)
  message(FATAL_ERROR "the fuzz targets need clang and the sanitizers (cmake --preset asan)")
endif()
set(FURROW_FUZZ_TARGETS
  fuzz_decoder:furrow_decoder
  fuzz_layout:furrow_decoder
  fuzz_config:furrow_campaign
  fuzz_csv:furrow_fieldlog
  fuzz_preset:furrow_simlink
  fuzz_scene:furrow_dem
  fuzz_http:furrow_web
  fuzz_result:furrow_sim_result)
foreach(entry ${FURROW_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 target)
  list(GET parts 1 lib)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE ${lib})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# The result validator's recipes start from a result of the tests' shape (tests/support/pass_files.hpp).
target_include_directories(fuzz_result PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(fuzz_result PRIVATE furrow_analysis)
# The daemon's config as app/ composes it (app/config_files.hpp).
target_include_directories(fuzz_config PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_link_libraries(fuzz_config PRIVATE furrow_outputs furrow_web)
add_custom_target(furrow_fuzz_targets)
foreach(entry ${FURROW_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 target)
  add_dependencies(furrow_fuzz_targets ${target})
endforeach()
# The libraries the targets use get libFuzzer's coverage instrumentation too (the sanitizers
# are on for everything in this build: FURROW_SANITIZE); furrow_campaign, which no target uses
# yet, too, so that every library of this build is instrumented alike.
foreach(lib furrow_common furrow_analysis furrow_decoder furrow_store furrow_h5 furrow_daq furrow_jobs furrow_fieldlog furrow_dem furrow_sim_result furrow_simlink
            furrow_web furrow_campaign)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
# The target names, for scripts/test.sh.
file(WRITE ${CMAKE_BINARY_DIR}/fuzz-targets.txt "")
foreach(entry ${FURROW_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 target)
  file(APPEND ${CMAKE_BINARY_DIR}/fuzz-targets.txt "${target}\n")
endforeach()
