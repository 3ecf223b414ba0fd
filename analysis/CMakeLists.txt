# What both sides of the comparison use: the steady state of a draft curve (MSER-5, window
# statistics, whether it levels off), the ASABE D497 draft, the narrow-tine theory (McKyes-Ali,
# Godwin-Spoor) and the depth trend of the draft (draft = a d^n). No dependency on the decoder or
# the DEM, so the field side, the simulation and the report each link it alone.
add_library(furrow_analysis STATIC src/steady_state.cpp src/asabe.cpp src/tine_theory.cpp src/depth_trend.cpp)
add_library(furrow::analysis ALIAS furrow_analysis)
target_include_directories(furrow_analysis PUBLIC include)
target_link_libraries(furrow_analysis PUBLIC nlohmann_json::nlohmann_json PRIVATE furrow_warnings)
