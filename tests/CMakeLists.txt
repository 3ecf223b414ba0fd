# Tests: one executable per area, discovered by gtest_discover_tests and labelled
# `unit` (fast, in-process) or `integration` (runs the furrow binary, sockets, ptys).
foreach(sub common decoder store daq fieldlog jobs app daemon simlink)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
