# Small pieces every folder uses: the error type, strict JSON reading, the progress bar.
add_library(furrow_common STATIC src/json_file.cpp src/progress.cpp src/text.cpp src/process_lock.cpp src/budget.cpp src/utc_time.cpp src/secret.cpp src/sandbox.cpp)
add_library(furrow::common ALIAS furrow_common)
target_include_directories(furrow_common PUBLIC include)
target_link_libraries(furrow_common PUBLIC nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
