// furrow replay / import-csv: a recording (or another logger's CSV) becomes a stored run.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <system_error>

#include "commands.hpp"
#include "config_files.hpp"
#include "furrow/campaign/follow_ups.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/fieldlog/replay.hpp"

namespace furrow::app {
namespace {

struct RunArgs {
  std::string input, db = "furrow.db", layout, calibration, geometry, name, texture, notes, mapping, started_at;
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
  cmd->add_option("--started-at", a.started_at,
                  "When the run started: ISO 8601 with a zone, 2026-04-14T08:31:02Z or 2026-04-14T10:31:02.5+02:00 "
                  "(default: as the file states it, else the time of the import)");
  cmd->add_flag("--json", a.json, "Print the stored run as JSON instead of its id");
  cmd->add_option("--sim-preset", a.preset, "Preset of the simulation queued for this depth")->capture_default_str();
  cmd->add_flag("--no-queue", a.no_queue, "Do not queue a simulation for this depth");
}

// A stored run queues the simulation at its depth and speed, as a run the daemon logged does,
// and says so. Returns the job's id (0: none) and whether it is new.
std::pair<std::int64_t, bool> queue_simulation(store::RunStore& st, const fieldlog::ReplayResult& r, const RunArgs& a) {
  if (a.no_queue) {
    std::fprintf(stderr, "furrow: no simulation queued (--no-queue)\n");
    return {0, false};
  }
  bool fresh = false;
  const auto id = campaign::queue_simulation_for(st, *st.get_run(r.run_id), a.preset, &fresh);
  if (id == 0) std::fprintf(stderr, "furrow: no simulation queued (the run has no samples)\n");
  else if (fresh) std::fprintf(stderr, "furrow: queued simulation job %lld (%g mm, %g m/s, preset %s)\n",
                               static_cast<long long>(id), a.depth, a.speed, a.preset.c_str());
  else std::fprintf(stderr, "furrow: no simulation queued: job %lld for %g mm at %g m/s (preset %s) is queued or done already\n",
                    static_cast<long long>(id), a.depth, a.speed, a.preset.c_str());
  return {id, fresh};
}

// --started-at as the store writes times; a time without a zone is refused (whose clock?).
std::string started_at_option(const std::string& text) {
  if (text.empty()) return "";
  const auto us = parse_date_time_us(text, false);
  if (!us)
    throw Error("--started-at: '" + text + "' is not an ISO 8601 time with a zone (2026-04-14T08:31:02Z, "
                "2026-04-14T10:31:02+02:00)");
  return utc_iso8601_us(*us, *us % 1000 == 0 ? TimeFormat::millis : TimeFormat::micros);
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
  o.info.started_at = started_at_option(a.started_at);
  return o;
}

// The run's id on stdout (or the run as JSON, with "started_from" and "simulation_job"), and on
// stderr where its start came from and what was queued.
void queue_and_print(store::RunStore& st, const fieldlog::ReplayResult& r, const RunArgs& a) {
  if (!r.warning.empty()) std::fprintf(stderr, "furrow: warning: %s\n", r.warning.c_str());
  std::fprintf(stderr, "furrow: run %lld started at %s, from %s\n", static_cast<long long>(r.run_id), r.started_at.c_str(),
               r.started_from.c_str());
  const auto [job, fresh] = queue_simulation(st, r, a);
  if (!a.json) {
    std::printf("%lld\n", static_cast<long long>(r.run_id));
    return;
  }
  auto j = st.get_run(r.run_id)->to_json();
  j["started_from"] = r.started_from;
  j["simulation_job"] = nlohmann::json{{"id", job ? nlohmann::json(job) : nlohmann::json(nullptr)}, {"queued", fresh}};
  std::printf("%s\n", j.dump(2).c_str());
}

// Runs `import` on the database at `db`, then queues and prints. A database the import made and
// could not fill is removed again (with SQLite's side files): a failed import leaves no empty
// file behind. An existing one keeps what it had: the import is one transaction.
template <class Import>
void into_database(const std::string& db, const RunArgs& a, Import import) {
  std::error_code ec;
  const bool existed = std::filesystem::exists(db, ec) || ec;
  std::optional<store::RunStore> st;
  fieldlog::ReplayResult r;
  try {
    st.emplace(db);
    r = import(*st);
  } catch (...) {
    st.reset();  // closed before its file goes
    if (!existed)
      for (const char* side : {"", "-journal", "-wal", "-shm"}) std::filesystem::remove(db + side, ec);
    throw;
  }
  queue_and_print(*st, r, a);
}

}  // namespace

void register_replay(CLI::App& app) {
  auto* cmd = app.add_subcommand("replay", "Store a recorded collector stream as a run; prints the run id");
  auto a = std::make_shared<RunArgs>();
  add_run_options(cmd, *a, true);
  cmd->callback([a] {
    auto opts = to_options(*a, true);  // configuration errors before the database is touched
    into_database(a->db, *a, [&](store::RunStore& st) { return fieldlog::replay_recording(st, a->input, std::move(opts)); });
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
    into_database(a->db, *a, [&](store::RunStore& st) { return fieldlog::import_csv(st, a->input, std::move(opts), mapping); });
  });
}

}  // namespace furrow::app
