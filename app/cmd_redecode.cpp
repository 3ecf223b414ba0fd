// furrow redecode: rebuild a run's samples from its raw journal, with other files.
#include <cstdio>

#include "commands.hpp"
#include "furrow/common/process_lock.hpp"
#include "furrow/fieldlog/rebuild.hpp"

namespace furrow::app {

void register_redecode(CLI::App& app) {
  auto* cmd = app.add_subcommand("redecode", "Rebuild a logged run from its raw journal (e.g. with a corrected calibration)");
  struct Args {
    long long run = 0;
    std::string db = "furrow.db", layout, calibration, geometry;
    bool force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("RUN", a->run, "Run id")->required();
  cmd->add_option("--db", a->db, "SQLite database")->capture_default_str();
  cmd->add_option("--layout", a->layout, "Frame layout JSON (default: the run's)");
  cmd->add_option("--calibration", a->calibration, "Calibration JSON (default: the run's)");
  cmd->add_option("--geometry", a->geometry, "Hitch geometry JSON (default: the run's)");
  cmd->add_flag("--force", a->force, "Replace the samples even when the journal gives fewer than the run holds");
  cmd->callback([a] {
    fieldlog::RebuildOverrides o;
    if (!a->layout.empty()) o.layout = decoder::FrameLayout::load(a->layout);
    if (!a->calibration.empty()) o.calibration = decoder::Calibration::load(a->calibration);
    if (!a->geometry.empty()) o.geometry = decoder::HitchGeometry::load(a->geometry);
    o.allow_fewer_samples = a->force;
    store::RunStore st(a->db);
    // The run being logged belongs to the daemon that logs it.
    if (const auto run = st.get_run(a->run); run && run->state == store::RunState::open) {
      if (const auto pid = ProcessLock::holder(database_lock_file(a->db)))
        throw Error("run " + std::to_string(a->run) + " is being logged by furrow serve (pid " + std::to_string(*pid) +
                    "); stop the run first");
    }
    fieldlog::rebuild_run_from_journal(st, a->run, o);
    std::printf("%s\n", st.get_run(a->run)->to_json().dump(2).c_str());
  });
}

}  // namespace furrow::app
