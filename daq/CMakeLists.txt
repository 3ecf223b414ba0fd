# Data acquisition: the collector simulator now; the live sources come with the daemon.
add_library(furrow_daq STATIC src/collector_sim.cpp)
add_library(furrow::daq ALIAS furrow_daq)
target_include_directories(furrow_daq PUBLIC include)
target_link_libraries(furrow_daq PUBLIC furrow_decoder PRIVATE furrow_warnings)
