// furrow redecode: rebuild a run's samples from its raw journal, with other files.
#include <cstdio>

#include "commands.hpp"
#include "furrow/fieldlog/rebuild.hpp"

namespace furrow::app {

void register_redecode(CLI::App& app) {
  auto* cmd = app.add_subcommand("redecode", "Rebuild a logged run from its raw journal (e.g. with a corrected calibration)");
  struct Args {
    long long run = 0;
    std::string db = "furrow.db", layout, calibration, geometry;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("RUN", a->run, "Run id")->required();
  cmd->add_option("--db", a->db, "SQLite database")->capture_default_str();
  cmd->add_option("--layout", a->layout, "Frame layout JSON (default: the run's)");
  cmd->add_option("--calibration", a->calibration, "Calibration JSON (default: the run's)");
  cmd->add_option("--geometry", a->geometry, "Hitch geometry JSON (default: the run's)");
  cmd->callback([a] {
    fieldlog::RebuildOverrides o;
    if (!a->layout.empty()) o.layout = decoder::FrameLayout::load(a->layout);
    if (!a->calibration.empty()) o.calibration = decoder::Calibration::load(a->calibration);
    if (!a->geometry.empty()) o.geometry = decoder::HitchGeometry::load(a->geometry);
    store::RunStore st(a->db);
    fieldlog::rebuild_run_from_journal(st, a->run, o);
    std::printf("%s\n", st.get_run(a->run)->to_json().dump(2).c_str());
  });
}

}  // namespace furrow::app
