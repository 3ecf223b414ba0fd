#include "furrow/fieldlog/field_logger.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "furrow/common/utc_time.hpp"
#include "furrow/fieldlog/rebuild.hpp"

namespace furrow::fieldlog {
namespace {

decoder::FrameLayout load_layout(const std::string& p) {
  return p.empty() ? decoder::FrameLayout::builtin_default() : decoder::FrameLayout::load(p);
}
decoder::Calibration load_calibration(const std::string& p) {
  return p.empty() ? decoder::Calibration::builtin_default() : decoder::Calibration::load(p);
}
decoder::HitchGeometry load_geometry(const std::string& p) {
  return p.empty() ? decoder::HitchGeometry::builtin_default() : decoder::HitchGeometry::load(p);
}
// The journal folder exists before its lock file can.
std::filesystem::path journal_lock_path(const std::string& dir) {
  std::filesystem::create_directories(dir);
  return journal_dir_lock_file(dir);
}
decoder::Calibration without_tare(decoder::Calibration c) {
  if (c.tare.mode == decoder::TareMode::window) c.tare.mode = decoder::TareMode::none;
  return c;
}
std::int64_t unix_us(daq::Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}
std::string iso(daq::Clock::time_point t) { return utc_iso8601(t, TimeFormat::millis); }

}  // namespace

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

std::string LiveSample::to_json() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"run_id\":%s,\"seq\":%llu,\"t_s\":%.4f,\"force_n\":[%.2f,%.2f,%.2f],\"draft_n\":%.2f,"
                "\"vertical_n\":%.2f,\"arrival_unix_us\":%lld}",
                run_id ? std::to_string(*run_id).c_str() : "null", static_cast<unsigned long long>(sample.seq),
                sample.t_s, sample.force_n[0], sample.force_n[1], sample.force_n[2], sample.draft_n, sample.vertical_n,
                static_cast<long long>(arrival_unix_us));
  return buf;
}

FieldLogger::FieldLogger(boost::asio::io_context& io, LoggerConfig cfg)
    : io_(io), cfg_(std::move(cfg)),
      db_lock_(database_lock_file(cfg_.database), "database " + cfg_.database),
      journal_lock_(journal_lock_path(cfg_.journal_dir), "journal folder " + cfg_.journal_dir),
      layout_(load_layout(cfg_.layout)), calibration_(load_calibration(cfg_.calibration)),
      geometry_(load_geometry(cfg_.geometry)),
      store_(cfg_.database, cfg_.integrity_check ? store::StoreCheck::full : store::StoreCheck::quick),
      stream_(layout_, without_tare(calibration_), geometry_.links_at(cfg_.default_depth_mm)), commit_timer_(io),
      flush_timer_(io), rate_timer_(io) {
  calibration_.check_channel_count(layout_.channels.size(),
                                   cfg_.calibration.empty() ? "built-in calibration" : cfg_.calibration);
}

FieldLogger::~FieldLogger() { stop(); }

void FieldLogger::note_error(const std::string& where, const std::string& what) {
  std::fprintf(stderr, "furrow serve: %s: %s\n", where.c_str(), what.c_str());
}

void FieldLogger::emit(const outputs::RunEvent& e) {
  for (const auto& [name, out] : outputs_) out->event(e);
}

namespace {
outputs::RunEvent gap_event(std::int64_t run_id, const store::Gap& g, daq::Clock::time_point at) {
  return {"gap", run_id, unix_us(at),
          {{"duration_s", g.duration_s}, {"frames_lost", g.frames_lost}, {"reason", g.reason}, {"started_at", g.started_at}}};
}
}  // namespace

void FieldLogger::recover_interrupted_runs() {
  for (const auto id : store_.runs_in_state(store::RunState::open)) {
    try {
      // Never with fewer samples than were committed (a journal that missed bytes): then the
      // committed samples stand and the run is only marked.
      const auto r = rebuild_run_from_journal(store_, id, {}, store::RunState::interrupted);
      recovered_.push_back("run " + std::to_string(id) + ": interrupted, " + std::to_string(r.samples) +
                           " samples rebuilt from the journal");
    } catch (const Error& e) {
      store_.set_state(id, store::RunState::interrupted);
      recovered_.push_back("run " + std::to_string(id) + ": interrupted, not rebuilt: " + e.what());
    }
    std::fprintf(stderr, "furrow serve: %s\n", recovered_.back().c_str());
  }
}

void FieldLogger::start() {
  recover_interrupted_runs();
  const std::string name =
      "journal-" + utc_now_iso8601(TimeFormat::compact) + "-" + std::to_string(static_cast<int>(getpid())) + ".frj";
  journal_ = std::make_unique<daq::JournalWriter>(std::filesystem::absolute(std::filesystem::path(cfg_.journal_dir) / name));
  if (!cfg_.source.empty()) {
    source_ = daq::make_source(io_, cfg_.source, cfg_.reconnect);
    source_status_ = source_->status();
    source_->start([this](std::span<const std::uint8_t> b, daq::Clock::time_point t) { on_chunk(b, t); },
                   [this](const daq::SourceStatus& s) { on_status(s); });
  }
  schedule_commit();
  schedule_flush();
  schedule_rates();
}

void FieldLogger::stop() {
  if (stopping_) return;
  stopping_ = true;
  if (source_) source_->stop();
  commit_timer_.cancel();
  flush_timer_.cancel();
  rate_timer_.cancel();
  if (run_) {
    // A clean shutdown with a run open: keep what arrived, and leave the run open so the next
    // start treats it like any interrupted run.
    try { commit_pending(); } catch (...) {}
  }
  flush_journal();
}

void FieldLogger::on_status(const daq::SourceStatus& s) {
  const auto was_state = source_status_.state;
  const bool was_up = was_state == daq::LinkState::up;
  source_status_ = s;
  if (s.state != was_state)
    emit({"link", run_ ? std::optional(run_->id) : std::nullopt, unix_us(daq::Clock::now()),
          {{"state", daq::link_state_name(s.state)},
           {"uri", s.uri},
           {"error", s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error)}}});
  if (s.state != daq::LinkState::up && was_up) {
    note_error(s.uri, std::string("link ") + daq::link_state_name(s.state) + (s.last_error.empty() ? "" : ": " + s.last_error));
    if (run_) run_->link_dropped = true;
  }
}

void FieldLogger::on_chunk(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival) {
  last_byte_at_ = arrival;
  if (journal_) {
    try {
      journal_->append(unix_us(arrival), bytes);
    } catch (const daq::JournalWriteError& e) {
      journal_failed(e, arrival);
    }
  }
  samples_.clear();
  stream_.feed(bytes, samples_);
  if (!run_) {
    for (const auto& s : samples_) publish(s, std::nullopt, arrival);
    return;
  }
  OpenRun& r = *run_;
  const bool gap = r.last_chunk_at &&
                   (r.link_dropped || std::chrono::duration<double>(arrival - *r.last_chunk_at).count() > cfg_.gap_threshold_s);
  const auto lost_before = r.pipeline.counters().frames_lost;
  const std::size_t first_new = r.pending.size();
  r.pipeline.feed(bytes, r.pending);
  if (gap) {
    store::Gap g;
    g.started_at = iso(*r.last_chunk_at);
    g.ended_at = iso(arrival);
    g.duration_s = std::chrono::duration<double>(arrival - *r.last_chunk_at).count();
    g.frames_lost = static_cast<std::int64_t>(r.pipeline.counters().frames_lost - lost_before);
    g.reason = r.link_dropped ? "link down: " + source_status_.last_error : "no bytes received";
    try {
      store_.add_gap(r.id, g);
    } catch (const Error& e) {
      store_error_ = e.what();
    }
    emit(gap_event(r.id, g, arrival));
    r.link_dropped = false;
  }
  r.last_chunk_at = arrival;
  for (std::size_t i = first_new; i < r.pending.size(); ++i) publish(r.pending[i], r.id, arrival);
}

void FieldLogger::publish(const decoder::Sample& s, std::optional<std::int64_t> run_id, daq::Clock::time_point arrival) {
  if (run_id != last_live_run_) {
    last_live_run_ = run_id;
    last_live_t_ = -1e300;
  }
  // Decimate by sample time to at most live_max_rate_hz events per second.
  if (s.t_s - last_live_t_ < 1.0 / cfg_.live_max_rate_hz - 1e-6) return;
  last_live_t_ = s.t_s;
  if (subscribers_.empty()) return;
  const LiveSample ls{run_id, s, unix_us(arrival)};
  for (auto it = subscribers_.begin(); it != subscribers_.end();) {
    auto next = std::next(it);  // a handler may unsubscribe itself
    it->second(ls);
    it = next;
  }
}

int FieldLogger::subscribe(LiveHandler h) {
  const int id = next_subscriber_++;
  subscribers_[id] = std::move(h);
  return id;
}
void FieldLogger::unsubscribe(int id) { subscribers_.erase(id); }

void FieldLogger::commit_pending() {
  if (!run_ || run_->pending.empty()) return;
  try {
    sql::Transaction tx(store_.db());
    store_.append_samples(run_->id, run_->pending);
    store_.update_progress(run_->id, run_->pipeline.counters(),
                           run_->committed + static_cast<std::int64_t>(run_->pending.size()));
    tx.commit();
    run_->committed += static_cast<std::int64_t>(run_->pending.size());
    for (const auto& [name, out] : outputs_) out->samples(run_->context, run_->pending);
    run_->pending.clear();
    store_error_.clear();
  } catch (const Error& e) {
    // The samples stay pending (and are in the journal); the next tick tries again.
    if (store_error_.empty()) note_error("store", e.what());
    store_error_ = e.what();
  }
}

void FieldLogger::schedule_commit() {
  commit_timer_.expires_after(std::chrono::milliseconds(cfg_.commit_interval_ms));
  commit_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || stopping_) return;
    commit_pending();
    schedule_commit();
  });
}

void FieldLogger::schedule_flush() {
  flush_timer_.expires_after(std::chrono::milliseconds(cfg_.journal_flush_interval_ms));
  flush_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || stopping_) return;
    flush_journal();
    schedule_flush();
  });
}

void FieldLogger::flush_journal() {
  if (!journal_) return;
  const auto now = daq::Clock::now();
  try {
    journal_->flush();
    journal_synced(now);
  } catch (const daq::JournalWriteError& e) {
    journal_failed(e, now);
  }
}

void FieldLogger::journal_failed(const daq::JournalWriteError& e, daq::Clock::time_point at) {
  JournalHealth& h = journal_health_;
  if (!h.failing_since) {
    h.failing_since = at;
    note_error("journal", std::string(e.what()) + " (decoding and storing go on; the journal misses these bytes)");
  }
  h.error = e.what();
  h.chunks_lost += e.records_lost;
  h.bytes_lost += e.bytes_lost;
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
    if (store_error_.empty()) note_error("store", se.what());
    store_error_ = se.what();
  }
}

void FieldLogger::close_journal_loss(OpenRun& r, daq::Clock::time_point at) {
  if (!r.journal_loss) return;
  r.journal_loss->ended_at = iso(at);
  try {
    if (r.journal_loss->id == 0) r.journal_loss->id = store_.add_journal_loss(r.id, *r.journal_loss);
    else store_.update_journal_loss(*r.journal_loss);
    r.journal_loss.reset();
  } catch (const Error& se) {
    store_error_ = se.what();
  }
}

void FieldLogger::journal_synced(daq::Clock::time_point at) {
  JournalHealth& h = journal_health_;
  if (!h.failing_since) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "writing again after %.1f s; %llu chunks (%llu bytes) in all were not journaled",
                std::chrono::duration<double>(at - *h.failing_since).count(),
                static_cast<unsigned long long>(h.chunks_lost), static_cast<unsigned long long>(h.bytes_lost));
  note_error("journal", buf);
  h.error.clear();
  h.failing_since.reset();
  if (run_) close_journal_loss(*run_, at);
}

void FieldLogger::schedule_rates() {
  rate_timer_.expires_after(std::chrono::seconds(1));
  rate_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || stopping_) return;
    const auto& c = stream_.counters();
    bytes_per_s_ = static_cast<double>(c.bytes_in - bytes_at_tick_);
    frames_per_s_ = static_cast<double>(c.good_frames - frames_at_tick_);
    bytes_at_tick_ = c.bytes_in;
    frames_at_tick_ = c.good_frames;
    if (!outputs_.empty()) {
      const outputs::DecodeTick tick{unix_us(daq::Clock::now()), open_run(),
                                     source_ ? daq::link_state_name(source_->status().state) : "none", bytes_per_s_,
                                     frames_per_s_, c};
      for (const auto& [name, out] : outputs_) out->decode_tick(tick);
    }
    schedule_rates();
  });
}

store::RunRow FieldLogger::start_run(const StartRunRequest& req) {
  if (run_) throw RequestError(409, "run " + std::to_string(run_->id) + " is open; stop it first");
  store::RunInfo info;
  char name[64];
  std::snprintf(name, sizeof name, "%.0f mm #%d", req.depth_setpoint_mm, req.repeat);
  info.name = req.name.empty() ? name : req.name;
  info.source = cfg_.source.empty() ? "none" : cfg_.source;
  info.depth_setpoint_mm = req.depth_setpoint_mm;
  info.speed_setpoint_mps = req.speed_setpoint_mps;
  info.repeat = req.repeat;
  info.soil = req.soil;
  info.layout = layout_.to_json();
  info.calibration = calibration_.to_json();
  info.geometry = geometry_.to_json();
  auto cal = calibration_;
  if (req.tare_window_s) {
    cal.tare.mode = decoder::TareMode::window;
    cal.tare.window_s = *req.tare_window_s;
  }
  std::int64_t id = 0;
  {
    sql::Transaction tx(store_.db());
    id = store_.create_run(info, store::RunState::open);
    if (journal_) store_.set_journal(id, {journal_->path().string(), static_cast<std::int64_t>(journal_->size()), std::nullopt});
    if (req.tare_window_s) store_.set_tare_window(id, *req.tare_window_s);
    tx.commit();
  }
  auto row = *store_.get_run(id);
  const outputs::RunContext context{id, utc_iso8601_to_unix_us(row.started_at), req.depth_setpoint_mm,
                                    req.speed_setpoint_mps, req.repeat};
  run_.emplace(OpenRun{id, context, decoder::Pipeline(layout_, cal, geometry_.links_at(req.depth_setpoint_mm)), {}, 0,
                       std::nullopt, false});
  emit({"run_started", id, context.started_unix_us,
        {{"name", row.info.name},
         {"depth_mm", req.depth_setpoint_mm},
         {"speed_mps", req.speed_setpoint_mps},
         {"repeat", req.repeat},
         {"tare_window_s", req.tare_window_s ? nlohmann::json(*req.tare_window_s) : nlohmann::json(nullptr)}}});
  return row;
}

store::RunRow FieldLogger::stop_run(std::int64_t id) {
  if (!run_ || run_->id != id) {
    if (!store_.get_run(id)) throw RequestError(404, "no run with id " + std::to_string(id));
    throw RequestError(409, "run " + std::to_string(id) + " is not open");
  }
  OpenRun& r = *run_;
  r.pipeline.finish(r.pending);
  if (r.link_dropped && r.last_chunk_at) {
    store::Gap g;
    g.started_at = iso(*r.last_chunk_at);
    g.ended_at = iso(daq::Clock::now());
    g.duration_s = std::chrono::duration<double>(daq::Clock::now() - *r.last_chunk_at).count();
    g.reason = "link down at stop: " + source_status_.last_error;
    store_.add_gap(id, g);
    emit(gap_event(id, g, daq::Clock::now()));
  }
  commit_pending();
  if (!r.pending.empty()) throw RequestError(503, "run " + std::to_string(id) + ": cannot store samples: " + store_error_);
  flush_journal();
  // The run's hole in the journal, if the journal still fails, ends with the run.
  close_journal_loss(r, daq::Clock::now());
  const auto samples = store_.samples(id);
  const auto summary = store::summarise(samples, r.pipeline.counters(), r.pipeline.zero_counts());
  {
    sql::Transaction tx(store_.db());
    store_.finish_run(id, summary, store::RunState::complete);
    if (journal_) store_.set_journal(id, {journal_->path().string(), store_.get_run(id)->journal->start,
                                          static_cast<std::int64_t>(journal_->size())});
    tx.commit();
  }
  run_.reset();
  auto row = *store_.get_run(id);
  auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  emit({"run_stopped", id, unix_us(daq::Clock::now()),
        {{"state", store::run_state_name(row.state)},
         {"samples", summary.sample_count},
         {"duration_s", summary.duration_s},
         {"mean_draft_n", opt(summary.mean_draft_n)},
         {"draft_stddev_n", opt(summary.draft_stddev_n)},
         {"frames_lost", summary.counters.frames_lost},
         {"crc_failures", summary.counters.crc_failures}}});
  if (summary.sample_count == 0)
    note_error("run " + std::to_string(id), "stopped with no samples (no sample frame arrived)");
  // What follows a finished run (a simulation queued at its depth) is the daemon's wiring, not
  // the logger's; a handler's failure is logged, the run is stored either way.
  if (on_run_finished_) {
    try {
      on_run_finished_(row);
    } catch (const std::exception& e) {
      note_error("run " + std::to_string(id), std::string("after the run: ") + e.what());
    }
  }
  return row;
}

nlohmann::json FieldLogger::status() const {
  nlohmann::json run = nullptr;
  if (run_) {
    const auto& c = run_->pipeline.counters();
    run = {{"id", run_->id}, {"samples", run_->committed + static_cast<std::int64_t>(run_->pending.size())},
           {"committed", run_->committed}, {"tare_done", run_->pipeline.tare_done()}, {"counters", c.to_json()}};
  }
  // The source's own status carries live byte counts; the copy kept here only tracks changes.
  nlohmann::json link = source_ ? source_->status().to_json() : nlohmann::json{{"uri", nullptr}, {"state", "none"}};
  double silent = -1;
  if (last_byte_at_) silent = std::chrono::duration<double>(daq::Clock::now() - *last_byte_at_).count();
  nlohmann::json outputs = nlohmann::json::object();
  for (const auto& [name, out] : outputs_) outputs[name] = out->status();
  return {{"link", link},
          {"outputs", outputs},
          {"bytes_per_s", bytes_per_s_},
          {"frames_per_s", frames_per_s_},
          {"silent_for_s", last_byte_at_ ? nlohmann::json(silent) : nlohmann::json(nullptr)},
          {"counters", stream_.counters().to_json()},
          {"open_run", run},
          {"journal", {{"path", journal_ ? journal_->path().string() : ""}, {"bytes", journal_ ? journal_->size() : 0},
                       {"error", journal_health_.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(journal_health_.error)},
                       {"failing_since", journal_health_.failing_since ? nlohmann::json(iso(*journal_health_.failing_since))
                                                                       : nlohmann::json(nullptr)},
                       {"chunks_lost", journal_health_.chunks_lost},
                       {"bytes_lost", journal_health_.bytes_lost}}},
          {"store", {{"path", cfg_.database}, {"error", store_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(store_error_)}}},
          {"recovered", recovered_}};
}

}  // namespace furrow::fieldlog
