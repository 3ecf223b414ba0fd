#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "furrow_version.hpp"
#include "service_notify.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/text.hpp"

int main(int argc, char** argv) {
  CLI::App app{"furrow: field draft of tillage tools, logged and checked against DEM simulation"};
  app.set_version_flag("--version", std::string("furrow ") + FURROW_VERSION + " (commit " + FURROW_COMMIT + ")");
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
  furrow::app::register_calibrate(app);
  furrow::app::register_soils(app);
  furrow::app::register_soiltest(app);
  furrow::app::register_tine(app);
  furrow::app::register_sweep(app);
  furrow::app::register_check_result(app);
  // Arguments end up in the database and in JSON answers (names, notes, paths): refuse text
  // that is not UTF-8 here, naming the argument, rather than store it.
  for (int i = 1; i < argc; ++i) {
    try {
      furrow::require_utf8(argv[i], "argument " + std::to_string(i));
    } catch (const furrow::Error& e) {
      std::fprintf(stderr, "furrow: error: %s: '%s'\n", e.what(), furrow::to_valid_utf8(argv[i]).c_str());
      return 1;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const furrow::Error& e) {
    std::fprintf(stderr, "%sfurrow: error: %s\n", furrow::app::journal_prefix(3), furrow::to_valid_utf8(e.what()).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%sfurrow: internal error: %s\n", furrow::app::journal_prefix(3), furrow::to_valid_utf8(e.what()).c_str());
    return 70;
  }
  return 0;
}
