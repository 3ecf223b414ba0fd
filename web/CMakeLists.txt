# The HTTP server (Boost.Beast), the API and, later, the report pages.
add_library(furrow_web STATIC src/http_server.cpp src/logger_api.cpp src/jobs_api.cpp src/http_client.cpp)
add_library(furrow::web ALIAS furrow_web)
target_include_directories(furrow_web PUBLIC include)
target_link_libraries(furrow_web PUBLIC furrow_fieldlog furrow_jobs Boost::headers Threads::Threads nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
