# The HTTP server (Boost.Beast), the API, and the report pages with their SVG charts.
add_library(furrow_web STATIC src/http_server.cpp src/logger_api.cpp src/jobs_api.cpp src/http_client.cpp
  src/svg_chart.cpp src/report.cpp src/report_api.cpp)
add_library(furrow::web ALIAS furrow_web)
target_include_directories(furrow_web PUBLIC include)
target_link_libraries(furrow_web PUBLIC furrow_fieldlog furrow_jobs furrow_store furrow_h5 furrow_analysis furrow_sim_result Boost::headers Threads::Threads
  nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
