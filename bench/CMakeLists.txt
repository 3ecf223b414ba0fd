# Benchmarks: small timed programs or Google Benchmark, never timed test assertions.
foreach(sub decoder daemon dem jobs sim web)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
