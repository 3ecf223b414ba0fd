add_executable(furrow_jobs_tests test_job_queue.cpp test_worker.cpp)
target_include_directories(furrow_jobs_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(furrow_jobs_tests PRIVATE furrow_jobs GTest::gtest_main Threads::Threads)
gtest_discover_tests(furrow_jobs_tests PROPERTIES LABELS unit)

# The job runner's mapping of a job to a simulation request, and the soil laboratory's terminal
# text (no simulation is run).
add_executable(furrow_sim_runner_tests test_sim_runner.cpp test_soil_lab_text.cpp)
target_include_directories(furrow_sim_runner_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(furrow_sim_runner_tests PRIVATE furrow_campaign GTest::gtest_main)
gtest_discover_tests(furrow_sim_runner_tests PROPERTIES LABELS unit)

# Replicas side by side against one after another (campaign::run_replicas): two 0.15 m passes of
# the test preset each way on the fixture's bed, then a two-replica pass job each way through a
# worker, in process; about 15 s.
add_executable(furrow_replica_tests test_replicas.cpp)
target_include_directories(furrow_replica_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_replica_tests PRIVATE FURROW_TEST_BED_CACHE="${CMAKE_BINARY_DIR}/test-bed-cache")
target_link_libraries(furrow_replica_tests PRIVATE furrow_campaign furrow_jobs furrow_store furrow_sim_result GTest::gtest_main)
gtest_discover_tests(furrow_replica_tests PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED test_bed
  RESOURCE_LOCK dem)

# The Slurm executor against fake sbatch, squeue and scancel scripts first on PATH (no cluster).
add_executable(furrow_slurm_executor_tests test_slurm_executor.cpp)
target_include_directories(furrow_slurm_executor_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(furrow_slurm_executor_tests PRIVATE furrow_campaign GTest::gtest_main)
gtest_discover_tests(furrow_slurm_executor_tests PROPERTIES LABELS unit)

# The worker with the real binary and the real DEM (test preset). Beds are cached in
# $FURROW_BED_CACHE, else in the build tree, so the bed is settled once.
add_executable(furrow_worker_integration_tests test_worker_integration.cpp)
target_include_directories(furrow_worker_integration_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(furrow_worker_integration_tests PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FURROW_EXE="$<TARGET_FILE:furrow>" FURROW_TEST_BED_CACHE="${CMAKE_BINARY_DIR}/test-bed-cache")
target_link_libraries(furrow_worker_integration_tests PRIVATE furrow_web furrow_jobs furrow_store GTest::gtest_main)
add_dependencies(furrow_worker_integration_tests furrow)
# These tests check the queue's plumbing, not the physics: they run the `test` preset's bed (the
# fixture's cache, same hash) with a 0.15 m pass instead of 0.5 m, from a preset directory made
# here, so each job takes seconds.
file(READ "${PROJECT_SOURCE_DIR}/simlink/presets/test.json" furrow_test_preset)
string(JSON furrow_test_preset SET "${furrow_test_preset}" travel_m 0.15)
string(JSON furrow_test_preset SET "${furrow_test_preset}" description
  "\"The test preset with a 0.15 m pass, for the worker integration tests (made by tests/jobs/CMakeLists.txt)\"")
file(WRITE "${CMAKE_BINARY_DIR}/test-presets/test.json" "${furrow_test_preset}")
# RESOURCE_LOCK dem: two DEM runs on two cores at once make each OpenMP team wait on the other's
# threads at every step, which costs far more than running them one after the other.
gtest_discover_tests(furrow_worker_integration_tests PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED test_bed
  RESOURCE_LOCK dem ENVIRONMENT "FURROW_PRESET_DIR=${CMAKE_BINARY_DIR}/test-presets")

# The queue's integration tests that drive the real binary and DEM on the same short test
# preset and bed cache (RESOURCE_LOCK dem, as above; `ONE_THREAD` for those whose passes are all
# below the engine's team threshold of 2048 spheres: they run beside the others instead).
function(furrow_dem_integration_test name source)
  set(lock RESOURCE_LOCK dem)
  if(ARGV2 STREQUAL "ONE_THREAD")
    set(lock "")
  endif()
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_compile_definitions(${name} PRIVATE FURROW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FURROW_EXE="$<TARGET_FILE:furrow>" FURROW_TEST_BED_CACHE="${CMAKE_BINARY_DIR}/test-bed-cache")
  target_link_libraries(${name} PRIVATE furrow_web furrow_jobs furrow_store furrow_h5 furrow_sim_result furrow_analysis GTest::gtest_main)
  add_dependencies(${name} furrow)
  gtest_discover_tests(${name} PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED test_bed
    ${lock} ENVIRONMENT "FURROW_PRESET_DIR=${CMAKE_BINARY_DIR}/test-presets")
endfunction()
# The soil calibration: one pass at a time on the test bed (1 900 spheres), so one thread.
furrow_dem_integration_test(furrow_calibration_integration_tests test_calibration_integration.cpp ONE_THREAD)
# Workers over HTTP: the daemon's worker API (fencing, bad uploads, cancel) and real
# `furrow worker --url` processes.
furrow_dem_integration_test(furrow_http_worker_tests test_http_worker.cpp)
# The Slurm executor on a real single-node Slurm cluster that the test starts (slurmctld,
# slurmd, munge from Debian's packages) and stops.
furrow_dem_integration_test(furrow_slurm_tests test_slurm.cpp)
