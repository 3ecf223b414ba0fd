# simlink: the DEM engine (engine/: bonded spheres, walls, moving triangle meshes, scene files,
# checkpoints) and, apart from it, the study's simulation built on it (study/: soil beds, the
# subsoiler, presets in presets/, the pass), with the pass's result file in result/, which the
# study writes and the report reads. The engine knows nothing of the study, the field side or
# the report.
add_subdirectory(engine)
add_subdirectory(result)
add_subdirectory(study)
