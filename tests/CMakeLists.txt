# Tests: one executable per area, discovered by gtest_discover_tests and labelled
# `unit` (fast, in-process) or `integration` (runs the furrow binary, sockets, ptys).

# The tests' own code is built with little optimisation: what they exercise (the engine, the
# decoder, the store, the servers) is in the libraries, built at the preset's level; the test
# files are gtest macros and fixtures. Measured on five test files: -O1 takes 24 % less compile
# CPU than -O3 (g++ 12), and under ASan -O0 52 % less than -O1 (clang 14), while the tests run
# as fast (RestingRegions.ASettledBed... under ASan: 31 s with its file at -O0 or -O1). CI's
# budget is the reason; bench/ times the libraries, never a test.
if(FURROW_SANITIZE)
  add_compile_options(-O0)
else()
  add_compile_options($<$<CONFIG:Release>:-O1>)
endif()
foreach(sub common analysis decoder store daq fieldlog jobs app daemon simlink web install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# The unit-test executables as one target, so the sanitizer run builds only what it runs.
add_custom_target(furrow_unit_tests)
foreach(t furrow_common_tests furrow_analysis_tests furrow_decoder_tests furrow_store_tests furrow_daq_tests furrow_fieldlog_tests furrow_jobs_tests
          furrow_simlink_tests furrow_web_tests furrow_sim_runner_tests furrow_slurm_executor_tests)
  if(TARGET ${t})
    add_dependencies(furrow_unit_tests ${t})
  endif()
endforeach()

# The sizes ARCHITECTURE.md limits (issue 36): no source file over 700 lines, no function over
# 120, no class over 60 members, outside tests (scripts/structure.py; SQL tables marked as such).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME Structure.NoFileFunctionOrClassPastItsLimit
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/structure.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(Structure.NoFileFunctionOrClassPastItsLimit PROPERTIES LABELS unit)
endif()
