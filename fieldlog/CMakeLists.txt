# Field logging: source -> journal -> decoder -> calibration -> store, runs started and
# stopped while the tractor drives, live samples for subscribers, crash recovery.
add_library(furrow_fieldlog STATIC src/config.cpp src/csv_mapping.cpp src/csv_text.cpp src/field_logger.cpp src/journal_guard.cpp
            src/live_feed.cpp src/run_recorder.cpp src/rebuild.cpp
            src/replay.cpp)
add_library(furrow::fieldlog ALIAS furrow_fieldlog)
target_include_directories(furrow_fieldlog PUBLIC include)
target_link_libraries(furrow_fieldlog PUBLIC furrow_daq furrow_store furrow_decoder furrow_outputs PRIVATE furrow_warnings)
