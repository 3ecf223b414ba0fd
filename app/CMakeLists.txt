file(GLOB FURROW_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(furrow ${FURROW_APP_SOURCES})
target_link_libraries(furrow PRIVATE furrow_simlink furrow_web furrow_jobs furrow_fieldlog furrow_store furrow_daq furrow_decoder furrow_h5 furrow_common CLI11::CLI11 furrow_warnings)
