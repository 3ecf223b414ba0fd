#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "furrow/common/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"furrow: field draft of tillage tools, logged and checked against DEM simulation"};
  app.require_subcommand(1);
  furrow::app::register_collector_sim(app);
  furrow::app::register_decode(app);
  furrow::app::register_replay(app);
  furrow::app::register_import_csv(app);
  furrow::app::register_runs(app);
  furrow::app::register_export(app);
  furrow::app::register_serve(app);
  furrow::app::register_run(app);
  furrow::app::register_tail(app);
  furrow::app::register_redecode(app);
  furrow::app::register_jobs(app);
  furrow::app::register_report(app);
  furrow::app::register_worker(app);
  furrow::app::register_dem(app);
  furrow::app::register_sim(app);
  furrow::app::register_tool(app);
  furrow::app::register_sim_plot(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const furrow::Error& e) {
    std::fprintf(stderr, "furrow: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "furrow: internal error: %s\n", e.what());
    return 70;
  }
  return 0;
}
