# libFuzzer targets (clang only): the decoder on arbitrary bytes, the layout parser on
# arbitrary JSON. Built by the `fuzz` preset; scripts/test.sh runs each for 60 s.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (cmake --preset fuzz)")
endif()
foreach(target fuzz_decoder fuzz_layout)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE furrow_decoder)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
# The libraries the targets use get coverage instrumentation and sanitizers too.
foreach(lib furrow_decoder furrow_common)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endforeach()
