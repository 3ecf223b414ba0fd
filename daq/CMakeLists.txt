add_library(furrow_daq INTERFACE)
