// furrow replay / import-csv: a recording (or another logger's CSV) becomes a stored run.
#include <cstdio>

#include "commands.hpp"
#include "config_files.hpp"
#include "furrow/campaign/follow_ups.hpp"
#include "furrow/fieldlog/replay.hpp"

namespace furrow::app {
namespace {

struct RunArgs {
  std::string input, db = "furrow.db", layout, calibration, geometry, name, texture, notes, mapping;
  double depth = -1, speed = -1, moisture = -1, porosity = -1;
  int repeat = 1;
  bool json = false;
  std::string preset = "quick";
  bool no_queue = false;
};

void add_run_options(CLI::App* cmd, RunArgs& a, bool with_layout) {
  cmd->add_option("INPUT", a.input, with_layout ? "Recording, or - for stdin" : "CSV file")->required();
  cmd->add_option("--db", a.db, "SQLite database")->capture_default_str();
  cmd->add_option("--depth-mm", a.depth, "Depth set-point, mm")->required()->check(CLI::Range(1.0, 2000.0));
  cmd->add_option("--speed-mps", a.speed, "Speed set-point, m/s")->required()->check(CLI::Range(0.01, 20.0));
  cmd->add_option("--repeat", a.repeat, "Repeat number at this depth")->capture_default_str();
  cmd->add_option("--name", a.name, "Run name (default: depth and repeat)");
  if (with_layout) cmd->add_option("--layout", a.layout, "Frame layout JSON");
  cmd->add_option("--calibration", a.calibration, "Calibration JSON");
  cmd->add_option("--geometry", a.geometry, "Hitch geometry JSON");
  cmd->add_option("--moisture-pct", a.moisture, "Soil moisture, % by weight");
  cmd->add_option("--porosity", a.porosity, "Soil porosity");
  cmd->add_option("--texture", a.texture, "Soil texture (fine, medium, coarse, or words)");
  cmd->add_option("--notes", a.notes, "Free notes");
  cmd->add_flag("--json", a.json, "Print the stored run as JSON instead of its id");
  cmd->add_option("--sim-preset", a.preset, "Preset of the simulation queued for this depth")->capture_default_str();
  cmd->add_flag("--no-queue", a.no_queue, "Do not queue a simulation for this depth");
}

// A stored run queues the simulation at its depth and speed, as a run the daemon logged does.
void queue_simulation(store::RunStore& st, const fieldlog::ReplayResult& r, const RunArgs& a) {
  if (!a.no_queue) campaign::queue_simulation_for(st, *st.get_run(r.run_id), a.preset);
}

fieldlog::ReplayOptions to_options(const RunArgs& a, bool with_layout) {
  fieldlog::ReplayOptions o{.info = {}, .layout = with_layout ? layout_or_default(a.layout)
                                                          : decoder::FrameLayout::builtin_default(),
                         .calibration = calibration_or_default(a.calibration),
                         .geometry = geometry_or_default(a.geometry)};
  o.info.depth_setpoint_mm = a.depth;
  o.info.speed_setpoint_mps = a.speed;
  o.info.repeat = a.repeat;
  char name[64];
  std::snprintf(name, sizeof name, "%.0f mm #%d", a.depth, a.repeat);
  o.info.name = a.name.empty() ? name : a.name;
  if (a.moisture >= 0) o.info.soil.moisture_pct = a.moisture;
  if (a.porosity >= 0) o.info.soil.porosity = a.porosity;
  if (!a.texture.empty()) o.info.soil.texture = a.texture;
  if (!a.notes.empty()) o.info.soil.notes = a.notes;
  return o;
}

void print_result(store::RunStore& st, const fieldlog::ReplayResult& r, bool json) {
  if (!r.warning.empty()) std::fprintf(stderr, "furrow: warning: %s\n", r.warning.c_str());
  if (json) std::printf("%s\n", st.get_run(r.run_id)->to_json().dump(2).c_str());
  else std::printf("%lld\n", static_cast<long long>(r.run_id));
}

}  // namespace

void register_replay(CLI::App& app) {
  auto* cmd = app.add_subcommand("replay", "Store a recorded collector stream as a run; prints the run id");
  auto a = std::make_shared<RunArgs>();
  add_run_options(cmd, *a, true);
  cmd->callback([a] {
    auto opts = to_options(*a, true);  // configuration errors before the database is touched
    store::RunStore st(a->db);
    const auto r = fieldlog::replay_recording(st, a->input, std::move(opts));
    queue_simulation(st, r, *a);
    print_result(st, r, a->json);
  });
}

void register_import_csv(CLI::App& app) {
  auto* cmd = app.add_subcommand("import-csv", "Store a CSV of the time and three link forces as a run (furrow's own "
                                                "columns, or catman's, Dewesoft's... with --mapping); prints the run id");
  auto a = std::make_shared<RunArgs>();
  add_run_options(cmd, *a, false);
  cmd->add_option("--mapping", a->mapping,
                  "Column mapping JSON: the columns, units, delimiter, decimal separator and encoding of another "
                  "logger's export (docs/csv-import.md)");
  cmd->callback([a] {
    auto opts = to_options(*a, false);
    const auto mapping = a->mapping.empty() ? fieldlog::CsvMapping{} : fieldlog::CsvMapping::load(a->mapping);
    store::RunStore st(a->db);
    const auto r = fieldlog::import_csv(st, a->input, std::move(opts), mapping);
    queue_simulation(st, r, *a);
    print_result(st, r, a->json);
  });
}

}  // namespace furrow::app
