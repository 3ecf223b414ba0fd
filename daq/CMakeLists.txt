# Data acquisition: the collector simulator, the byte sources (serial, TCP, UDP, file) on
# Boost.Asio, and the raw journal.
add_library(furrow_daq STATIC
  src/collector_sim.cpp
  src/link_base.cpp src/source_registry.cpp
  src/serial_source.cpp src/tcp_source.cpp src/tcp_listen_source.cpp src/udp_source.cpp src/file_source.cpp
  src/journal.cpp src/recording.cpp)
add_library(furrow::daq ALIAS furrow_daq)
target_include_directories(furrow_daq PUBLIC include PRIVATE src)
# Asio is header-only in Boost 1.74; BoostConfig defines Boost::headers (Boost::boost is an alias).
if(TARGET Boost::headers)
  set(FURROW_BOOST_HEADERS Boost::headers)
else()
  set(FURROW_BOOST_HEADERS Boost::boost)
endif()
target_link_libraries(furrow_daq PUBLIC furrow_decoder furrow_common nlohmann_json::nlohmann_json ${FURROW_BOOST_HEADERS}
  Threads::Threads PRIVATE furrow_warnings)
