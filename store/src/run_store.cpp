#include "furrow/store/run_store.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ostream>
#include <limits>
#include <ctime>

#include "furrow/common/utc_time.hpp"
#include "furrow/analysis/steady_state.hpp"

namespace furrow::store {

// One migration per schema version, in order; the SQL text of each (structure: table).
const std::vector<std::string_view>& migrations() {
  static const std::vector<std::string_view> m = {
      // v1: runs and samples.
      R"sql(
CREATE TABLE runs (
  id                   INTEGER PRIMARY KEY,
  name                 TEXT NOT NULL,
  state                TEXT NOT NULL CHECK (state IN ('open', 'complete', 'interrupted')),
  started_at           TEXT NOT NULL,
  ended_at             TEXT,
  source               TEXT NOT NULL,
  depth_setpoint_mm    REAL NOT NULL,
  speed_setpoint_mps   REAL NOT NULL,
  repeat_no            INTEGER NOT NULL DEFAULT 1,
  soil_moisture_pct    REAL,
  soil_porosity        REAL,
  soil_texture         TEXT,
  notes                TEXT,
  layout_json          TEXT NOT NULL,
  calibration_json     TEXT NOT NULL,
  geometry_json        TEXT NOT NULL,
  tare_zero_counts     TEXT,
  counters_json        TEXT NOT NULL DEFAULT '{}',
  sample_count         INTEGER NOT NULL DEFAULT 0,
  duration_s           REAL,
  mean_draft_n         REAL,
  steady_start_s       REAL,
  draft_stddev_n       REAL,
  draft_peak_to_peak_n REAL
);
CREATE INDEX runs_by_depth ON runs (depth_setpoint_mm, speed_setpoint_mps);
CREATE TABLE samples (
  run_id        INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  seq           INTEGER NOT NULL,
  t_s           REAL NOT NULL,
  segment       INTEGER NOT NULL,
  count_top     REAL,           -- NULL where the source had newtons, not counts (CSV import)
  count_left    REAL,
  count_right   REAL,
  force_top_n   REAL NOT NULL,
  force_left_n  REAL NOT NULL,
  force_right_n REAL NOT NULL,
  draft_n       REAL NOT NULL,
  vertical_n    REAL NOT NULL,
  PRIMARY KEY (run_id, seq)
) WITHOUT ROWID;
)sql",
      // v2: live logging. Where a run's bytes are in the raw journal, its tare window, and
      // the link outages while it was open.
      R"sql(
ALTER TABLE runs ADD COLUMN journal_path TEXT;
ALTER TABLE runs ADD COLUMN journal_start INTEGER;
ALTER TABLE runs ADD COLUMN journal_end INTEGER;
ALTER TABLE runs ADD COLUMN tare_window_s REAL;
CREATE TABLE gaps (
  id           INTEGER PRIMARY KEY,
  run_id       INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  started_at   TEXT NOT NULL,
  ended_at     TEXT,
  duration_s   REAL,
  frames_lost  INTEGER NOT NULL DEFAULT 0,
  reason       TEXT NOT NULL
);
CREATE INDEX gaps_by_run ON gaps (run_id);
)sql",
      // v3: the simulation job queue.
      R"sql(
CREATE TABLE jobs (
  id                 INTEGER PRIMARY KEY,
  params_json        TEXT NOT NULL,
  params_hash        TEXT NOT NULL,
  depth_setpoint_mm  REAL NOT NULL,
  speed_setpoint_mps REAL NOT NULL,
  preset             TEXT NOT NULL,
  state              TEXT NOT NULL CHECK (state IN ('queued', 'running', 'done', 'failed', 'cancelled')),
  progress           REAL NOT NULL DEFAULT 0,
  created_at         TEXT NOT NULL,
  started_at         TEXT,
  finished_at        TEXT,
  attempts           INTEGER NOT NULL DEFAULT 0,
  completions        INTEGER NOT NULL DEFAULT 0,
  worker             TEXT,
  heartbeat_unix_s   REAL,
  cancel_requested   INTEGER NOT NULL DEFAULT 0,
  checkpoint_path    TEXT,
  result_path        TEXT,
  summary_json       TEXT,
  error              TEXT
);
-- At most one live (queued, running or done) job per parameter set: six field runs at three
-- depths give three jobs, whoever inserts first.
CREATE UNIQUE INDEX jobs_one_live_per_hash ON jobs (params_hash) WHERE state IN ('queued', 'running', 'done');
CREATE INDEX jobs_by_state ON jobs (state, id);
)sql",
      // v4: the steady-state window's end, and whether it was set by hand on the report.
      R"sql(
ALTER TABLE runs ADD COLUMN steady_end_s REAL;
ALTER TABLE runs ADD COLUMN steady_manual INTEGER NOT NULL DEFAULT 0;
UPDATE runs SET steady_end_s = (SELECT max(t_s) FROM samples WHERE samples.run_id = runs.id)
  WHERE steady_start_s IS NOT NULL;
)sql",
      // v5: the stretches of a live run that the raw journal missed (docs/store.md).
      R"sql(
CREATE TABLE journal_losses (
  id              INTEGER PRIMARY KEY,
  run_id          INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  started_at      TEXT NOT NULL,
  ended_at        TEXT,
  journal_offset  INTEGER NOT NULL,
  chunks          INTEGER NOT NULL DEFAULT 0,
  bytes           INTEGER NOT NULL DEFAULT 0,
  error           TEXT NOT NULL
);
CREATE INDEX journal_losses_by_run ON journal_losses (run_id);
)sql",
      // v6: calibrated soil models, each with its provenance (docs/calibration.md).
      R"sql(
CREATE TABLE soil_models (
  id                 INTEGER PRIMARY KEY,
  name               TEXT NOT NULL UNIQUE,
  base_preset        TEXT NOT NULL,
  preset_hash        TEXT NOT NULL,
  preset_path        TEXT NOT NULL,
  preset_json        TEXT NOT NULL,
  depth_setpoint_mm  REAL NOT NULL,
  speed_setpoint_mps REAL NOT NULL,
  target_n           REAL NOT NULL,
  run_ids_json       TEXT NOT NULL,
  strength_pa        REAL NOT NULL,
  converged          INTEGER NOT NULL,
  calibration_json   TEXT NOT NULL,
  created_at         TEXT NOT NULL
);
CREATE INDEX soil_models_by_base ON soil_models (base_preset, id);
)sql",
      // v7: the virtual soil laboratory's results (furrow soiltest), per soil (docs/store.md).
      R"sql(
CREATE TABLE soil_tests (
  id            INTEGER PRIMARY KEY,
  soil          TEXT NOT NULL CHECK (soil <> ''),
  kind          TEXT NOT NULL CHECK (kind IN ('triaxial', 'shear')),
  preset_hash   TEXT NOT NULL DEFAULT '',
  summary_json  TEXT NOT NULL,
  curves_json   TEXT NOT NULL,
  h5_path       TEXT NOT NULL DEFAULT '',
  created_at    TEXT NOT NULL
);
CREATE INDEX soil_tests_by_soil ON soil_tests (soil, kind, id);
)sql",
      // v8: the batch system's job that runs a simulation job (docs/store.md), e.g. "slurm:1234".
      R"sql(
ALTER TABLE jobs ADD COLUMN executor_job TEXT;
)sql",
      // v9: sweeps, grids of depths x speeds queued as jobs (docs/store.md).
      R"sql(
CREATE TABLE sweeps (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  spec_json   TEXT NOT NULL,
  created_at  TEXT NOT NULL
);
)sql",
  };
  return m;
}


RunStore::RunStore(const std::filesystem::path& path, StoreCheck check) : db_(path) {
  if (check != StoreCheck::none) {
    const auto problems = db_.check_integrity(check == StoreCheck::full);
    if (!problems.empty()) {
      std::string list;
      for (std::size_t i = 0; i < problems.size() && i < 3; ++i) list += (i ? "; " : "") + problems[i];
      if (problems.size() > 3) list += "; ...";
      std::replace(list.begin(), list.end(), '\n', ' ');
      throw Error(path.string() + ": the database is damaged (" +
                  (check == StoreCheck::full ? "integrity_check" : "quick_check") + ": " + list +
                  "). Nothing was written to it. Move it aside and keep it: the runs furrow serve logged can be "
                  "rebuilt from their raw journals into a new database (`furrow replay JOURNAL.frj --db new.db "
                  "--depth-mm D --speed-mps S`), and the rest salvaged with sqlite3's .dump "
                  "(docs/store.md, Failure modes)");
    }
  }
  db_.migrate(migrations());
  insert_sample_ = db_.prepare(
      "INSERT INTO samples (run_id, seq, t_s, segment, count_top, count_left, count_right, "
      "force_top_n, force_left_n, force_right_n, draft_n, vertical_n) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
}

const char* run_state_name(RunState s) {
  switch (s) {
    case RunState::open: return "open";
    case RunState::complete: return "complete";
    case RunState::interrupted: return "interrupted";
  }
  return "open";
}

RunState run_state_from_name(std::string_view name) {
  for (const RunState s : {RunState::open, RunState::complete, RunState::interrupted})
    if (name == run_state_name(s)) return s;
  throw Error("unknown run state '" + std::string(name) + "' (expected open, complete or interrupted)");
}

std::ostream& operator<<(std::ostream& os, RunState s) { return os << run_state_name(s); }

std::int64_t RunStore::create_run(const RunInfo& info, RunState state) {
  auto st = db_.prepare(
      "INSERT INTO runs (name, state, started_at, source, depth_setpoint_mm, speed_setpoint_mps, "
      "repeat_no, soil_moisture_pct, soil_porosity, soil_texture, notes, layout_json, "
      "calibration_json, geometry_json) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
  st.bind(1, std::string_view(info.name)).bind(2, std::string_view(run_state_name(state)))
      .bind(3, std::string_view(info.started_at.empty() ? utc_now_iso8601(TimeFormat::millis) : info.started_at))
      .bind(4, std::string_view(info.source))
      .bind(5, info.depth_setpoint_mm).bind(6, info.speed_setpoint_mps).bind(7, info.repeat)
      .bind(8, info.soil.moisture_pct).bind(9, info.soil.porosity).bind(10, info.soil.texture)
      .bind(11, info.soil.notes).bind(12, std::string_view(info.layout.dump()))
      .bind(13, std::string_view(info.calibration.dump()))
      .bind(14, std::string_view(info.geometry.dump()));
  st.run();
  return db_.last_insert_rowid();
}

void RunStore::append_samples(std::int64_t run_id, std::span<const decoder::Sample> samples) {
  auto& st = insert_sample_;
  for (const auto& s : samples) {
    st.bind(1, run_id).bind(2, static_cast<std::int64_t>(s.seq)).bind(3, s.t_s)
        .bind(4, static_cast<std::int64_t>(s.segment));
    for (int i = 0; i < 3; ++i) {
      const double c = s.counts[static_cast<std::size_t>(i)];
      if (std::isnan(c)) st.bind(5 + i, std::nullopt); else st.bind(5 + i, c);
    }
    st.bind(8, s.force_n[0]).bind(9, s.force_n[1]).bind(10, s.force_n[2])
        .bind(11, s.draft_n).bind(12, s.vertical_n);
    st.run();
  }
}

void RunStore::finish_run(std::int64_t run_id, const RunSummary& s, RunState state) {
  // A window set by hand on the report outlives a redecode: it is applied again to the new samples.
  std::optional<SteadyWindow> manual;
  {
    auto q = db_.prepare("SELECT steady_start_s, steady_end_s FROM runs WHERE id = ?1 AND steady_manual = 1");
    q.bind(1, run_id);
    if (q.step() && !q.is_null(0) && !q.is_null(1)) manual = SteadyWindow{q.column_double(0), q.column_double(1)};
  }
  auto st = db_.prepare(
      "UPDATE runs SET state = ?2, ended_at = ?3, counters_json = ?4, tare_zero_counts = ?5, "
      "sample_count = ?6, duration_s = ?7, mean_draft_n = ?8, steady_start_s = ?9, "
      "draft_stddev_n = ?10, draft_peak_to_peak_n = ?11, steady_end_s = ?12, steady_manual = 0 WHERE id = ?1");
  const nlohmann::json tare = s.tare_zero_counts;
  st.bind(1, run_id).bind(2, std::string_view(run_state_name(state))).bind(3, std::string_view(utc_now_iso8601()))
      .bind(4, std::string_view(s.counters.to_json().dump())).bind(5, std::string_view(tare.dump()))
      .bind(6, s.sample_count).bind(7, s.duration_s).bind(8, s.mean_draft_n).bind(9, s.steady_start_s)
      .bind(10, s.draft_stddev_n).bind(11, s.draft_peak_to_peak_n).bind(12, s.steady_end_s);
  st.run();
  if (manual) {
    try {
      set_steady_window(run_id, manual);
    } catch (const Error&) {
      // The new samples no longer fill the old window: the automatic one stands.
    }
  }
}

void RunStore::draft_series(std::int64_t run_id, std::vector<double>& t, std::vector<double>& draft) {
  t.clear();
  draft.clear();
  auto c = db_.prepare("SELECT sample_count FROM runs WHERE id = ?1");
  c.bind(1, run_id);
  if (c.step()) {
    t.reserve(static_cast<std::size_t>(c.column_int(0)));
    draft.reserve(static_cast<std::size_t>(c.column_int(0)));
  }
  auto st = db_.prepare("SELECT t_s, draft_n FROM samples WHERE run_id = ?1 ORDER BY seq");
  st.bind(1, run_id);
  while (st.step()) {
    t.push_back(st.column_double(0));
    draft.push_back(st.column_double(1));
  }
}

void RunStore::set_steady_window(std::int64_t run_id, const std::optional<SteadyWindow>& w) {
  std::vector<double> t, draft;
  draft_series(run_id, t, draft);
  auto st = db_.prepare(
      "UPDATE runs SET mean_draft_n = ?2, steady_start_s = ?3, steady_end_s = ?4, draft_stddev_n = ?5, "
      "draft_peak_to_peak_n = ?6, steady_manual = ?7 WHERE id = ?1");
  st.bind(1, run_id);
  if (!w) {
    const auto ss = analysis::mser5(draft);
    if (ss.count == 0) {
      st.bind(2, std::nullopt).bind(3, std::nullopt).bind(4, std::nullopt).bind(5, std::nullopt).bind(6, std::nullopt);
    } else {
      st.bind(2, ss.mean).bind(3, t[ss.start_index]).bind(4, t.back()).bind(5, ss.stddev).bind(6, ss.peak_to_peak());
    }
    st.bind(7, 0).run();
    return;
  }
  if (!(w->start_s < w->end_s)) throw Error("steady window: start_s must be before end_s");
  const auto first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), w->start_s) - t.begin());
  const auto last = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), w->end_s) - t.begin());
  if (last <= first || last - first < kMinSteadySamples)
    throw Error("steady window [" + std::to_string(w->start_s) + ", " + std::to_string(w->end_s) + "] s holds " +
                std::to_string(last > first ? last - first : 0) + " samples; at least " +
                std::to_string(kMinSteadySamples) + " are needed");
  const auto ss = analysis::window_stats(draft, first, last);
  st.bind(2, ss.mean).bind(3, w->start_s).bind(4, w->end_s).bind(5, ss.stddev).bind(6, ss.peak_to_peak()).bind(7, 1).run();
}

void RunStore::delete_samples(std::int64_t run_id) {
  auto st = db_.prepare("DELETE FROM samples WHERE run_id = ?1");
  st.bind(1, run_id).run();
}

void RunStore::update_progress(std::int64_t run_id, const decoder::DecodeCounters& c, std::int64_t n) {
  auto st = db_.prepare("UPDATE runs SET counters_json = ?2, sample_count = ?3 WHERE id = ?1");
  st.bind(1, run_id).bind(2, std::string_view(c.to_json().dump())).bind(3, n).run();
}

void RunStore::set_journal(std::int64_t run_id, const JournalSpan& j) {
  auto st = db_.prepare("UPDATE runs SET journal_path = ?2, journal_start = ?3, journal_end = ?4 WHERE id = ?1");
  st.bind(1, run_id).bind(2, std::string_view(j.path)).bind(3, j.start);
  if (j.end) st.bind(4, *j.end); else st.bind(4, std::nullopt);
  st.run();
}

void RunStore::set_tare_window(std::int64_t run_id, double w) {
  auto st = db_.prepare("UPDATE runs SET tare_window_s = ?2 WHERE id = ?1");
  st.bind(1, run_id).bind(2, w).run();
}

void RunStore::set_started_at(std::int64_t run_id, const std::string& started_at) {
  auto st = db_.prepare("UPDATE runs SET started_at = ?2 WHERE id = ?1");
  st.bind(1, run_id).bind(2, std::string_view(started_at)).run();
}

void RunStore::set_config_json(std::int64_t run_id, const nlohmann::json& layout, const nlohmann::json& cal,
                               const nlohmann::json& geom) {
  auto st = db_.prepare("UPDATE runs SET layout_json = ?2, calibration_json = ?3, geometry_json = ?4 WHERE id = ?1");
  st.bind(1, run_id).bind(2, std::string_view(layout.dump())).bind(3, std::string_view(cal.dump()))
      .bind(4, std::string_view(geom.dump())).run();
}

void RunStore::set_state(std::int64_t run_id, RunState state) {
  auto st = db_.prepare("UPDATE runs SET state = ?2 WHERE id = ?1");
  st.bind(1, run_id).bind(2, std::string_view(run_state_name(state))).run();
}

std::int64_t RunStore::add_gap(std::int64_t run_id, const Gap& g) {
  auto st = db_.prepare(
      "INSERT INTO gaps (run_id, started_at, ended_at, duration_s, frames_lost, reason) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  st.bind(1, run_id).bind(2, std::string_view(g.started_at)).bind(3, std::string_view(g.ended_at))
      .bind(4, g.duration_s).bind(5, g.frames_lost).bind(6, std::string_view(g.reason)).run();
  return db_.last_insert_rowid();
}

std::vector<Gap> RunStore::gaps(std::int64_t run_id) {
  auto st = db_.prepare(
      "SELECT id, started_at, ifnull(ended_at, ''), ifnull(duration_s, 0), frames_lost, reason FROM gaps "
      "WHERE run_id = ?1 ORDER BY id");
  st.bind(1, run_id);
  std::vector<Gap> out;
  while (st.step())
    out.push_back({st.column_int(0), st.column_text(1), st.column_text(2), st.column_double(3), st.column_int(4),
                   st.column_text(5)});
  return out;
}

std::int64_t RunStore::add_journal_loss(std::int64_t run_id, const JournalLoss& l) {
  auto st = db_.prepare(
      "INSERT INTO journal_losses (run_id, started_at, ended_at, journal_offset, chunks, bytes, error) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  st.bind(1, run_id).bind(2, std::string_view(l.started_at));
  if (l.ended_at.empty()) st.bind(3, std::nullopt); else st.bind(3, std::string_view(l.ended_at));
  st.bind(4, l.journal_offset).bind(5, l.chunks).bind(6, l.bytes).bind(7, std::string_view(l.error)).run();
  return db_.last_insert_rowid();
}

void RunStore::update_journal_loss(const JournalLoss& l) {
  auto st = db_.prepare("UPDATE journal_losses SET ended_at = ?2, chunks = ?3, bytes = ?4, error = ?5 WHERE id = ?1");
  st.bind(1, l.id);
  if (l.ended_at.empty()) st.bind(2, std::nullopt); else st.bind(2, std::string_view(l.ended_at));
  st.bind(3, l.chunks).bind(4, l.bytes).bind(5, std::string_view(l.error)).run();
}

std::vector<JournalLoss> RunStore::journal_losses(std::int64_t run_id) {
  auto st = db_.prepare(
      "SELECT id, started_at, ifnull(ended_at, ''), journal_offset, chunks, bytes, error FROM journal_losses "
      "WHERE run_id = ?1 ORDER BY id");
  st.bind(1, run_id);
  std::vector<JournalLoss> out;
  while (st.step())
    out.push_back({st.column_int(0), st.column_text(1), st.column_text(2), st.column_int(3), st.column_int(4),
                   st.column_int(5), st.column_text(6)});
  return out;
}

nlohmann::json JournalLoss::to_json() const {
  return {{"id", id},
          {"started_at", started_at},
          {"ended_at", ended_at.empty() ? nlohmann::json(nullptr) : nlohmann::json(ended_at)},
          {"journal_offset", journal_offset},
          {"chunks", chunks},
          {"bytes", bytes},
          {"error", error}};
}

std::vector<std::int64_t> RunStore::runs_in_state(RunState state) {
  auto st = db_.prepare("SELECT id FROM runs WHERE state = ?1 ORDER BY id");
  st.bind(1, std::string_view(run_state_name(state)));
  std::vector<std::int64_t> out;
  while (st.step()) out.push_back(st.column_int(0));
  return out;
}

nlohmann::json Gap::to_json() const {
  return {{"id", id}, {"started_at", started_at}, {"ended_at", ended_at}, {"duration_s", duration_s},
          {"frames_lost", frames_lost}, {"reason", reason}};
}

void RunStore::delete_run(std::int64_t run_id) {
  auto st = db_.prepare("DELETE FROM runs WHERE id = ?1");
  st.bind(1, run_id).run();
}

namespace {
constexpr const char* kRunColumns =
    "id, name, state, started_at, ifnull(ended_at, ''), source, depth_setpoint_mm, "
    "speed_setpoint_mps, repeat_no, soil_moisture_pct, soil_porosity, soil_texture, notes, "
    "layout_json, calibration_json, geometry_json, ifnull(tare_zero_counts, '[0,0,0]'), "
    "counters_json, sample_count, ifnull(duration_s, 0), mean_draft_n, steady_start_s, "
    "draft_stddev_n, draft_peak_to_peak_n, journal_path, journal_start, journal_end, tare_window_s, "
    "steady_end_s, steady_manual";

RunRow read_run(sql::Statement& st) {
  RunRow r;
  r.id = st.column_int(0);
  r.info.name = st.column_text(1);
  r.state = run_state_from_name(st.column_text(2));
  r.started_at = st.column_text(3);
  r.ended_at = st.column_text(4);
  r.info.source = st.column_text(5);
  r.info.depth_setpoint_mm = st.column_double(6);
  r.info.speed_setpoint_mps = st.column_double(7);
  r.info.repeat = static_cast<int>(st.column_int(8));
  r.info.soil.moisture_pct = st.column_opt_double(9);
  r.info.soil.porosity = st.column_opt_double(10);
  if (!st.is_null(11)) r.info.soil.texture = st.column_text(11);
  if (!st.is_null(12)) r.info.soil.notes = st.column_text(12);
  r.info.layout = nlohmann::json::parse(st.column_text(13));
  r.info.calibration = nlohmann::json::parse(st.column_text(14));
  r.info.geometry = nlohmann::json::parse(st.column_text(15));
  r.summary.tare_zero_counts = nlohmann::json::parse(st.column_text(16)).get<std::array<double, 3>>();
  r.summary.counters = decoder::DecodeCounters::from_json(nlohmann::json::parse(st.column_text(17)));
  r.summary.sample_count = st.column_int(18);
  r.summary.duration_s = st.column_double(19);
  r.summary.mean_draft_n = st.column_opt_double(20);
  r.summary.steady_start_s = st.column_opt_double(21);
  r.summary.draft_stddev_n = st.column_opt_double(22);
  r.summary.draft_peak_to_peak_n = st.column_opt_double(23);
  if (!st.is_null(24)) {
    JournalSpan j;
    j.path = st.column_text(24);
    j.start = st.column_int(25);
    if (!st.is_null(26)) j.end = st.column_int(26);
    r.journal = j;
  }
  r.tare_window_s = st.column_opt_double(27);
  r.summary.steady_end_s = st.column_opt_double(28);
  r.summary.steady_manual = st.column_int(29) != 0;
  return r;
}
}  // namespace

std::vector<RunRow> RunStore::list_runs() {
  auto st = db_.prepare(std::string("SELECT ") + kRunColumns + " FROM runs ORDER BY id");
  std::vector<RunRow> out;
  while (st.step()) out.push_back(read_run(st));
  return out;
}

std::optional<RunRow> RunStore::get_run(std::int64_t id) {
  auto st = db_.prepare(std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?1");
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return read_run(st);
}

std::vector<decoder::Sample> RunStore::samples(std::int64_t run_id) {
  auto st = db_.prepare(
      "SELECT seq, t_s, segment, count_top, count_left, count_right, force_top_n, force_left_n, "
      "force_right_n, draft_n, vertical_n FROM samples WHERE run_id = ?1 ORDER BY seq");
  st.bind(1, run_id);
  std::vector<decoder::Sample> out;
  while (st.step()) {
    decoder::Sample s;
    s.seq = static_cast<std::uint64_t>(st.column_int(0));
    s.t_s = st.column_double(1);
    s.segment = static_cast<std::uint32_t>(st.column_int(2));
    for (int i = 0; i < 3; ++i) {
      s.counts[static_cast<std::size_t>(i)] = st.is_null(3 + i) ? NAN : st.column_double(3 + i);
      s.force_n[static_cast<std::size_t>(i)] = st.column_double(6 + i);
    }
    s.draft_n = st.column_double(9);
    s.vertical_n = st.column_double(10);
    out.push_back(s);
  }
  return out;
}

RunSummary summarise(std::span<const decoder::Sample> samples, const decoder::DecodeCounters& counters,
                     const std::array<double, 3>& tare) {
  RunSummary s;
  s.counters = counters;
  s.tare_zero_counts = tare;
  s.sample_count = static_cast<std::int64_t>(samples.size());
  if (samples.empty()) return s;
  s.duration_s = samples.back().t_s - samples.front().t_s;
  std::vector<double> draft(samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) draft[i] = samples[i].draft_n;
  const auto ss = analysis::mser5(draft);
  if (ss.count > 0) {
    s.mean_draft_n = ss.mean;
    s.steady_start_s = samples[ss.start_index].t_s;
    s.steady_end_s = samples.back().t_s;
    s.draft_stddev_n = ss.stddev;
    s.draft_peak_to_peak_n = ss.peak_to_peak();
  }
  return s;
}

SampleAppender::SampleAppender(RunStore& store, std::int64_t run_id, std::size_t batch, bool keep_drafts)
    : store_(store), run_id_(run_id), batch_(std::max<std::size_t>(batch, 1)), keep_drafts_(keep_drafts) {
  pending_.reserve(batch_ + 64);
}

void SampleAppender::write() {
  if (!pending_.empty()) store_.append_samples(run_id_, pending_);
}

void SampleAppender::written() {
  if (pending_.empty()) return;
  if (appended_ == 0) first_t_ = pending_.front().t_s;
  last_t_ = pending_.back().t_s;
  for (const auto& s : pending_) {
    if (keep_drafts_) {
      if (in_batch_ == 0) batch_start_t_.push_back(s.t_s);
      drafts_.push_back(s.draft_n);
    }
    // The same sums, in the same order, as analysis::mser5 makes of the whole series.
    batch_sum_ += s.draft_n;
    if (++in_batch_ == 5) {
      batch_means_.push_back(batch_sum_ / 5);
      batch_sum_ = 0;
      in_batch_ = 0;
    }
  }
  appended_ += static_cast<std::int64_t>(pending_.size());
  pending_.clear();
}

RunSummary SampleAppender::summary(const decoder::DecodeCounters& counters, const std::array<double, 3>& tare) {
  flush();
  RunSummary s;
  s.counters = counters;
  s.tare_zero_counts = tare;
  s.sample_count = appended_;
  if (appended_ == 0) return s;
  s.duration_s = last_t_ - first_t_;
  // MSER-5's cut is at a batch's first sample (analysis::mser5 cuts the same series there).
  const std::size_t start = analysis::mser5_start(batch_means_);
  if (keep_drafts_) window_from_memory(s, start);
  else window_from_store(s, start);
  return s;
}

void SampleAppender::window_from_memory(RunSummary& s, std::size_t start) const {
  // What summarise() does with the whole run: analysis::mser5 is window_stats from its cut.
  const auto ss = analysis::window_stats(drafts_, start, drafts_.size());
  if (ss.count == 0) return;
  s.mean_draft_n = ss.mean;
  s.steady_start_s = batch_start_t_[start / 5];
  s.steady_end_s = last_t_;
  s.draft_stddev_n = ss.stddev;
  s.draft_peak_to_peak_n = ss.peak_to_peak();
}

void SampleAppender::window_from_store(RunSummary& s, std::size_t start_index) {
  const auto start = static_cast<std::int64_t>(start_index);
  // The window's statistics from the stored drafts, in two passes as analysis::window_stats
  // makes them, so the figures are those summarise() gives to the last bit.
  auto q = store_.db().prepare("SELECT t_s, draft_n FROM samples WHERE run_id = ?1 ORDER BY seq LIMIT -1 OFFSET ?2");
  q.bind(1, run_id_).bind(2, start);
  double sum = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo, start_t = 0;
  std::int64_t n = 0;
  while (q.step()) {
    const double d = q.column_double(1);
    if (n == 0) start_t = q.column_double(0);
    sum += d;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    ++n;
  }
  if (n == 0) return;
  const double mean = sum / static_cast<double>(n);
  q.reset();
  double ss = 0;
  while (q.step()) {
    const double dv = q.column_double(1) - mean;
    ss += dv * dv;
  }
  s.mean_draft_n = mean;
  s.steady_start_s = start_t;
  s.steady_end_s = last_t_;
  s.draft_stddev_n = n > 1 ? std::sqrt(ss / (static_cast<double>(n) - 1)) : 0.0;
  s.draft_peak_to_peak_n = hi - lo;
}

nlohmann::json RunRow::to_json() const {
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  auto opts = [](const std::optional<std::string>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  return {{"id", id}, {"name", info.name}, {"state", run_state_name(state)}, {"started_at", started_at},
          {"ended_at", ended_at}, {"source", info.source},
          {"depth_setpoint_mm", info.depth_setpoint_mm}, {"speed_setpoint_mps", info.speed_setpoint_mps},
          {"repeat", info.repeat},
          {"soil", {{"moisture_pct", opt(info.soil.moisture_pct)}, {"porosity", opt(info.soil.porosity)},
                    {"texture", opts(info.soil.texture)}, {"notes", opts(info.soil.notes)}}},
          {"counters", summary.counters.to_json()}, {"tare_zero_counts", summary.tare_zero_counts},
          {"sample_count", summary.sample_count}, {"duration_s", summary.duration_s},
          {"mean_draft_n", opt(summary.mean_draft_n)}, {"steady_start_s", opt(summary.steady_start_s)},
          {"steady_end_s", opt(summary.steady_end_s)}, {"steady_manual", summary.steady_manual},
          {"draft_stddev_n", opt(summary.draft_stddev_n)},
          {"draft_peak_to_peak_n", opt(summary.draft_peak_to_peak_n)},
          {"tare_window_s", opt(tare_window_s)},
          {"journal", journal ? nlohmann::json{{"path", journal->path}, {"start", journal->start},
                                               {"end", journal->end ? nlohmann::json(*journal->end) : nlohmann::json(nullptr)}}
                              : nlohmann::json(nullptr)}};
}

}  // namespace furrow::store
