# Placeholder until the DEM core lands: an empty library so the tree configures.
add_library(furrow_simlink INTERFACE)
