#include "furrow/fieldlog/run_recorder.hpp"

#include <cstdio>

#include "furrow/common/request_error.hpp"
#include "furrow/common/utc_time.hpp"
#include "logger_notes.hpp"

namespace furrow::fieldlog {

using detail::iso;
using detail::note_error;
using detail::unix_us;

StartRunRequest StartRunRequest::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw RequestError(400, "body: expected a JSON object");
  static const char* allowed[] = {"depth_setpoint_mm", "speed_setpoint_mps", "repeat", "name", "notes",
                                  "moisture_pct", "porosity", "texture", "tare_window_s"};
  for (const auto& [k, v] : j.items()) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || k == a;
    if (!ok) throw RequestError(400, "body: unknown field '" + k + "'");
  }
  auto num = [&](const char* k, double lo, double hi) -> std::optional<double> {
    if (!j.contains(k)) return std::nullopt;
    if (!j[k].is_number()) throw RequestError(400, std::string("field '") + k + "': expected a number");
    const double v = j[k].get<double>();
    if (!(v >= lo && v <= hi))
      throw RequestError(400, std::string("field '") + k + "': " + std::to_string(v) + " is outside [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  };
  auto str = [&](const char* k) -> std::optional<std::string> {
    if (!j.contains(k)) return std::nullopt;
    if (!j[k].is_string()) throw RequestError(400, std::string("field '") + k + "': expected a string");
    return j[k].get<std::string>();
  };
  StartRunRequest r;
  const auto depth = num("depth_setpoint_mm", 1, 2000);
  const auto speed = num("speed_setpoint_mps", 0.01, 20);
  if (!depth) throw RequestError(400, "field 'depth_setpoint_mm': missing");
  if (!speed) throw RequestError(400, "field 'speed_setpoint_mps': missing");
  r.depth_setpoint_mm = *depth;
  r.speed_setpoint_mps = *speed;
  r.repeat = static_cast<int>(num("repeat", 1, 1000).value_or(1));
  r.name = str("name").value_or("");
  r.soil.notes = str("notes");
  r.soil.moisture_pct = num("moisture_pct", 0, 100);
  r.soil.porosity = num("porosity", 0, 1);
  r.soil.texture = str("texture");
  r.tare_window_s = num("tare_window_s", 0.01, 600);
  return r;
}

void emit(const OutputList& outputs, const outputs::RunEvent& e) {
  for (const auto& [name, out] : outputs) out->event(e);
}

namespace {
outputs::RunEvent gap_event(std::int64_t run_id, const store::Gap& g, daq::Clock::time_point at) {
  return {"gap", run_id, unix_us(at),
          {{"duration_s", g.duration_s}, {"frames_lost", g.frames_lost}, {"reason", g.reason}, {"started_at", g.started_at}}};
}
}  // namespace

RunRecorder::RunRecorder(store::RunStore& store, RunFiles files, double gap_threshold_s, const OutputList& outputs)
    : store_(store), files_(std::move(files)), gap_threshold_s_(gap_threshold_s), outputs_(outputs) {}

void RunRecorder::store_failed(const Error& e, bool note) {
  if (note && store_error_.empty()) note_error("store", e.what());
  store_error_ = e.what();
}

store::RunRow RunRecorder::start(const StartRunRequest& req, const daq::JournalWriter* journal) {
  if (run_) throw RequestError(409, "run " + std::to_string(run_->id) + " is open; stop it first");
  store::RunInfo info;
  char name[64];
  std::snprintf(name, sizeof name, "%.0f mm #%d", req.depth_setpoint_mm, req.repeat);
  info.name = req.name.empty() ? name : req.name;
  info.source = files_.source;
  info.depth_setpoint_mm = req.depth_setpoint_mm;
  info.speed_setpoint_mps = req.speed_setpoint_mps;
  info.repeat = req.repeat;
  info.soil = req.soil;
  info.layout = files_.layout.to_json();
  info.calibration = files_.calibration.to_json();
  info.geometry = files_.geometry.to_json();
  auto cal = files_.calibration;
  if (req.tare_window_s) {
    cal.tare.mode = decoder::TareMode::window;
    cal.tare.window_s = *req.tare_window_s;
  }
  std::int64_t id = 0;
  {
    sql::Transaction tx(store_.db());
    id = store_.create_run(info, store::RunState::open);
    if (journal) store_.set_journal(id, {journal->path().string(), static_cast<std::int64_t>(journal->size()), std::nullopt});
    if (req.tare_window_s) store_.set_tare_window(id, *req.tare_window_s);
    tx.commit();
  }
  auto row = *store_.get_run(id);
  const outputs::RunContext context{id, utc_iso8601_to_unix_us(row.started_at), req.depth_setpoint_mm,
                                    req.speed_setpoint_mps, req.repeat, row.info.name};
  run_.emplace(store_, id, context, decoder::Pipeline(files_.layout, cal, files_.geometry.links_at(req.depth_setpoint_mm)));
  emit(outputs_, {"run_started", id, context.started_unix_us,
                  {{"name", row.info.name},
                   {"depth_mm", req.depth_setpoint_mm},
                   {"speed_mps", req.speed_setpoint_mps},
                   {"repeat", req.repeat},
                   {"tare_window_s", req.tare_window_s ? nlohmann::json(*req.tare_window_s) : nlohmann::json(nullptr)}}});
  return row;
}

std::span<const decoder::Sample> RunRecorder::feed(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival,
                                                   const std::string& link_error) {
  if (!run_) return {};
  OpenRun& r = *run_;
  const bool gap = r.last_chunk_at &&
                   (r.link_dropped || std::chrono::duration<double>(arrival - *r.last_chunk_at).count() > gap_threshold_s_);
  const auto lost_before = r.pipeline.counters().frames_lost;
  auto& pending = r.samples.pending();
  const std::size_t first_new = pending.size();
  r.pipeline.feed(bytes, pending);
  if (gap) {
    store::Gap g;
    g.started_at = iso(*r.last_chunk_at);
    g.ended_at = iso(arrival);
    g.duration_s = std::chrono::duration<double>(arrival - *r.last_chunk_at).count();
    g.frames_lost = static_cast<std::int64_t>(r.pipeline.counters().frames_lost - lost_before);
    g.reason = r.link_dropped ? "link down: " + link_error : "no bytes received";
    try {
      store_.add_gap(r.id, g);
    } catch (const Error& e) {
      store_failed(e, false);
    }
    emit(outputs_, gap_event(r.id, g, arrival));
    r.link_dropped = false;
  }
  r.last_chunk_at = arrival;
  return std::span<const decoder::Sample>(pending).subspan(first_new);
}

void RunRecorder::commit() {
  if (!run_ || run_->samples.pending().empty()) return;
  OpenRun& r = *run_;
  try {
    sql::Transaction tx(store_.db());
    r.samples.write();
    store_.update_progress(r.id, r.pipeline.counters(), r.samples.count());
    tx.commit();
    for (const auto& [name, out] : outputs_) out->samples(r.context, r.samples.pending());
    r.samples.written();
    store_error_.clear();
  } catch (const Error& e) {
    // The samples stay pending (and are in the journal); the next tick tries again.
    store_failed(e, true);
  }
}

void RunRecorder::journal_lost(const daq::JournalWriteError& e, daq::Clock::time_point at) {
  if (!run_ || e.records_lost == 0) return;
  // The run's coverage by the journal has a hole: say where, and how big, in the store.
  auto& loss = run_->journal_loss;
  try {
    if (!loss) {
      loss.emplace();
      loss->started_at = iso(at);
      loss->journal_offset = static_cast<std::int64_t>(e.lost_from);
      loss->chunks = static_cast<std::int64_t>(e.records_lost);
      loss->bytes = static_cast<std::int64_t>(e.bytes_lost);
      loss->error = e.what();
      loss->id = store_.add_journal_loss(run_->id, *loss);
    } else {
      loss->chunks += static_cast<std::int64_t>(e.records_lost);
      loss->bytes += static_cast<std::int64_t>(e.bytes_lost);
      loss->error = e.what();
      store_.update_journal_loss(*loss);
    }
  } catch (const Error& se) {
    // The same disk may be full for the store too; the loss is kept in memory and written
    // with the next update.
    store_failed(se, true);
  }
}

void RunRecorder::journal_recovered(daq::Clock::time_point at) {
  if (run_) close_journal_loss(at);
}

void RunRecorder::close_journal_loss(daq::Clock::time_point at) {
  auto& loss = run_->journal_loss;
  if (!loss) return;
  loss->ended_at = iso(at);
  try {
    if (loss->id == 0) loss->id = store_.add_journal_loss(run_->id, *loss);
    else store_.update_journal_loss(*loss);
    loss.reset();
  } catch (const Error& se) {
    store_error_ = se.what();
  }
}

void RunRecorder::end_input(std::int64_t id, const std::string& link_error) {
  if (!run_ || run_->id != id) {
    if (!store_.get_run(id)) throw RequestError(404, "no run with id " + std::to_string(id));
    throw RequestError(409, "run " + std::to_string(id) + " is not open");
  }
  OpenRun& r = *run_;
  r.pipeline.finish(r.samples.pending());
  if (r.link_dropped && r.last_chunk_at) {
    store::Gap g;
    g.started_at = iso(*r.last_chunk_at);
    g.ended_at = iso(daq::Clock::now());
    g.duration_s = std::chrono::duration<double>(daq::Clock::now() - *r.last_chunk_at).count();
    g.reason = "link down at stop: " + link_error;
    store_.add_gap(id, g);
    emit(outputs_, gap_event(id, g, daq::Clock::now()));
  }
  commit();
  if (!r.samples.pending().empty())
    throw RequestError(503, "run " + std::to_string(id) + ": cannot store samples: " + store_error_);
}

store::RunRow RunRecorder::finish(const daq::JournalWriter* journal) {
  OpenRun& r = *run_;
  const std::int64_t id = r.id;
  // The run's hole in the journal, if the journal still fails, ends with the run.
  close_journal_loss(daq::Clock::now());
  const auto summary = r.samples.summary(r.pipeline.counters(), r.pipeline.zero_counts());
  {
    sql::Transaction tx(store_.db());
    store_.finish_run(id, summary, store::RunState::complete);
    if (journal)
      store_.set_journal(id, {journal->path().string(), store_.get_run(id)->journal->start, static_cast<std::int64_t>(journal->size())});
    tx.commit();
  }
  run_.reset();
  auto row = *store_.get_run(id);
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  emit(outputs_, {"run_stopped", id, unix_us(daq::Clock::now()),
                  {{"state", store::run_state_name(row.state)},
                   {"samples", summary.sample_count},
                   {"duration_s", summary.duration_s},
                   {"mean_draft_n", opt(summary.mean_draft_n)},
                   {"draft_stddev_n", opt(summary.draft_stddev_n)},
                   {"frames_lost", summary.counters.frames_lost},
                   {"crc_failures", summary.counters.crc_failures}}});
  if (summary.sample_count == 0)
    note_error("run " + std::to_string(id), "stopped with no samples (no sample frame arrived)");
  return row;
}

nlohmann::json RunRecorder::status() const {
  if (!run_) return nullptr;
  return {{"id", run_->id}, {"samples", run_->samples.count()}, {"committed", run_->samples.appended()},
          {"tare_done", run_->pipeline.tare_done()}, {"counters", run_->pipeline.counters().to_json()}};
}

}  // namespace furrow::fieldlog
