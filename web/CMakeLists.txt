add_library(furrow_web INTERFACE)
