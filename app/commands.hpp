#pragma once
// Each subcommand of `furrow` lives in its own cmd_*.cpp and registers itself here.
#include <CLI/CLI.hpp>

namespace furrow::app {
void register_collector_sim(CLI::App& app);
void register_decode(CLI::App& app);
void register_replay(CLI::App& app);
void register_import_csv(CLI::App& app);
void register_runs(CLI::App& app);
void register_export(CLI::App& app);
void register_serve(CLI::App& app);
void register_run(CLI::App& app);
void register_tail(CLI::App& app);
void register_redecode(CLI::App& app);
void register_jobs(CLI::App& app);
void register_report(CLI::App& app);  // the HTML report (cmd_report.cpp)
void register_worker(CLI::App& app);  // runs queued simulation jobs (cmd_worker.cpp)
void register_dem(CLI::App& app);  // simlink's DEM engine (cmd_dem.cpp)
void register_sim(CLI::App& app);   // the subsoiler simulation (cmd_sim.cpp)
void register_tool(CLI::App& app);  // tool export (cmd_sim.cpp)
void register_sim_plot(CLI::App& app);  // draft curves as SVG (cmd_sim_plot.cpp)
void register_calibrate(CLI::App& app);  // the soil calibration (cmd_calibrate.cpp)
void register_soils(CLI::App& app);      // the calibrated soil models (cmd_calibrate.cpp)
void register_soiltest(CLI::App& app);   // the virtual soil laboratory (cmd_soiltest.cpp)
void register_tine(CLI::App& app);       // narrow-tine draft theory (cmd_tine.cpp)
void register_sweep(CLI::App& app);      // grids of depths x speeds (cmd_sweep.cpp)
void register_check_result(CLI::App& app);  // an uploaded result checked (cmd_check_result.cpp)
}  // namespace furrow::app
