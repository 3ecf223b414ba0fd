# The LIGGGHTS yardstick's furrow side: the pass exported for LIGGGHTS and the one steady-state
# rule for both engines' curves (bench/sim/liggghts_pass.sh, bench/sim/LIGGGHTS.md).
add_executable(furrow_liggghts_scene liggghts_scene.cpp)
target_link_libraries(furrow_liggghts_scene PRIVATE furrow_simlink furrow_warnings)
