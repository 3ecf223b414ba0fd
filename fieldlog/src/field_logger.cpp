#include "furrow/fieldlog/field_logger.hpp"

#include <cstdio>
#include <filesystem>

#include "furrow/fieldlog/rebuild.hpp"
#include "logger_notes.hpp"

namespace furrow::fieldlog {

using detail::note_error;
using detail::note_info;
using detail::unix_us;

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

}  // namespace

FieldLogger::FieldLogger(boost::asio::io_context& io, LoggerConfig cfg)
    : io_(io), cfg_(std::move(cfg)),
      db_lock_(database_lock_file(cfg_.database), "database " + cfg_.database),
      journal_lock_(journal_lock_path(cfg_.journal_dir), "journal folder " + cfg_.journal_dir),
      layout_(load_layout(cfg_.layout)), calibration_(load_calibration(cfg_.calibration)),
      geometry_(load_geometry(cfg_.geometry)),
      store_(cfg_.database, cfg_.integrity_check ? store::StoreCheck::full : store::StoreCheck::quick),
      stream_(layout_, without_tare(calibration_), geometry_.links_at(cfg_.default_depth_mm)),
      recorder_(store_, {layout_, calibration_, geometry_, cfg_.source.empty() ? "none" : cfg_.source}, cfg_.gap_threshold_s,
                outputs_),
      live_(cfg_.live_max_rate_hz), commit_timer_(io), flush_timer_(io), rate_timer_(io) {
  calibration_.check_channel_count(layout_.channels.size(),
                                   cfg_.calibration.empty() ? "built-in calibration" : cfg_.calibration);
  // A hole in the journal while a run is open is the run's (recorded with it in the store).
  journal_.on_loss([this](const daq::JournalWriteError& e, daq::Clock::time_point at) { recorder_.journal_lost(e, at); });
  journal_.on_recovered([this](daq::Clock::time_point at) { recorder_.journal_recovered(at); });
}

FieldLogger::~FieldLogger() { stop(); }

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
    std::fprintf(stderr, "%sfurrow serve: %s\n", journal_prefix(4), recovered_.back().c_str());
  }
}

void FieldLogger::start() {
  recover_interrupted_runs();
  journal_.open(cfg_.journal_dir);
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
  // A clean shutdown with a run open: keep what arrived, and leave the run open so the next
  // start treats it like any interrupted run.
  try { recorder_.commit(); } catch (...) {}
  journal_.flush();
}

void FieldLogger::on_status(const daq::SourceStatus& s) {
  const auto was_state = source_status_.state;
  const bool was_up = was_state == daq::LinkState::up;
  source_status_ = s;
  if (s.state != was_state)
    emit(outputs_, {"link", open_run(), unix_us(daq::Clock::now()),
                    {{"state", daq::link_state_name(s.state)},
                     {"uri", s.uri},
                     {"error", s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error)}}});
  if (s.state != daq::LinkState::up && was_up) recorder_.link_dropped();
  log_link_change(s, was_up);
}

// A link that fails (a serial device missing, a refused connection) or comes back, on stderr
// for the journal: once per new error text, not once per retry.
void FieldLogger::log_link_change(const daq::SourceStatus& s, bool was_up) {
  if (s.state == daq::LinkState::up) {
    if (!was_up && !logged_link_problem_.empty()) note_info(s.uri, "link up again");
    logged_link_problem_.clear();
    return;
  }
  if (s.state == daq::LinkState::finished || s.state == daq::LinkState::connecting) return;
  const std::string problem = std::string("link ") + daq::link_state_name(s.state) + (s.last_error.empty() ? "" : ": " + s.last_error);
  if (problem == logged_link_problem_) return;
  note_error(s.uri, problem + (was_up ? "" : " (retrying)"));
  logged_link_problem_ = problem;
}

void FieldLogger::on_chunk(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival) {
  last_byte_at_ = arrival;
  journal_.append(arrival, bytes);
  samples_.clear();
  stream_.feed(bytes, samples_);
  const auto run = open_run();
  if (!run) {
    for (const auto& s : samples_) live_.publish(s, std::nullopt, unix_us(arrival));
    return;
  }
  for (const auto& s : recorder_.feed(bytes, arrival, source_status_.last_error)) live_.publish(s, run, unix_us(arrival));
}

void FieldLogger::schedule_commit() {
  commit_timer_.expires_after(std::chrono::milliseconds(cfg_.commit_interval_ms));
  commit_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || stopping_) return;
    recorder_.commit();
    schedule_commit();
  });
}

void FieldLogger::schedule_flush() {
  flush_timer_.expires_after(std::chrono::milliseconds(cfg_.journal_flush_interval_ms));
  flush_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || stopping_) return;
    journal_.flush();
    schedule_flush();
  });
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

store::RunRow FieldLogger::start_run(const StartRunRequest& req) { return recorder_.start(req, journal_.writer()); }

store::RunRow FieldLogger::stop_run(std::int64_t id) {
  recorder_.end_input(id, source_status_.last_error);
  journal_.flush();
  auto row = recorder_.finish(journal_.writer());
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

std::vector<decoder::Sample> FieldLogger::run_samples(std::int64_t run_id) {
  auto out = store_.samples(run_id);
  const auto pending = recorder_.pending(run_id);
  out.insert(out.end(), pending.begin(), pending.end());
  return out;
}

nlohmann::json FieldLogger::status() const {
  // The source's own status carries live byte counts; the copy kept here only tracks changes.
  nlohmann::json link = source_ ? source_->status().to_json() : nlohmann::json{{"uri", nullptr}, {"state", "none"}};
  double silent = -1;
  if (last_byte_at_) silent = std::chrono::duration<double>(daq::Clock::now() - *last_byte_at_).count();
  nlohmann::json outputs = nlohmann::json::object();
  for (const auto& [name, out] : outputs_) outputs[name] = out->status();
  const auto& store_error = recorder_.store_error();
  return {{"link", link},
          {"outputs", outputs},
          {"bytes_per_s", bytes_per_s_},
          {"frames_per_s", frames_per_s_},
          {"silent_for_s", last_byte_at_ ? nlohmann::json(silent) : nlohmann::json(nullptr)},
          {"counters", stream_.counters().to_json()},
          {"open_run", recorder_.status()},
          {"journal", journal_.status()},
          {"store", {{"path", cfg_.database}, {"error", store_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(store_error)}}},
          {"recovered", recovered_}};
}

}  // namespace furrow::fieldlog
