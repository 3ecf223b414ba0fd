# The HTTP server (Boost.Beast), the API, and the report pages with their SVG charts.

# The pages' style sheet and scripts (assets/) are compiled in, as decoder's defaults are.
set(FURROW_ASSETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/assets/report.css FURROW_REPORT_CSS)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/assets/error-trap.js FURROW_ERROR_TRAP_JS)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/assets/api.js FURROW_API_JS)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/assets/depth.js FURROW_DEPTH_JS)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/assets/live.js FURROW_LIVE_JS)
configure_file(src/assets.cpp.in ${FURROW_ASSETS_CPP} @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  assets/report.css assets/error-trap.js assets/api.js assets/depth.js assets/live.js)

add_library(furrow_web STATIC src/http_server.cpp src/http_config.cpp src/logger_api.cpp src/jobs_api.cpp src/worker_api.cpp src/job_client.cpp src/http_client.cpp
  src/svg_chart.cpp src/report_model.cpp src/study_formats.cpp src/report_api.cpp
  src/page_parts.cpp src/page_runs.cpp src/page_depth.cpp src/page_summary.cpp src/page_soil.cpp src/page_live.cpp src/page_sweep.cpp
  src/page_document.cpp src/report_text.cpp ${FURROW_ASSETS_CPP})
add_library(furrow::web ALIAS furrow_web)
# A few sources per translation unit: most include Beast and nlohmann-json, whose templates each
# file would otherwise instantiate and optimise again (CI's budget).
set_target_properties(furrow_web PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
set_source_files_properties(${FURROW_ASSETS_CPP} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# g++ takes a source included into the unity file for a header, and so warns of a class whose
# member's type is in that source's anonymous namespace: true only of real headers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(furrow_web PRIVATE -Wno-subobject-linkage)
endif()
target_include_directories(furrow_web PUBLIC include PRIVATE src)
target_link_libraries(furrow_web PUBLIC furrow_comparison furrow_fieldlog furrow_jobs furrow_store furrow_h5 furrow_analysis furrow_sim_result Boost::headers Threads::Threads
  nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
