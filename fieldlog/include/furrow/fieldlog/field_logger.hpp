#pragma once
// The laptop beside the field: one source, the raw journal (JournalGuard), the decoder
// pipeline, the run store with the open run (RunRecorder), and the live feed (LiveFeed).
// Everything runs on one io_context thread; HTTP handlers call in on that same thread.
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "furrow/common/process_lock.hpp"
#include "furrow/common/request_error.hpp"
#include "furrow/daq/source.hpp"
#include "furrow/decoder/pipeline.hpp"
#include "furrow/decoder/sample.hpp"
#include "furrow/fieldlog/config.hpp"
#include "furrow/fieldlog/journal_guard.hpp"
#include "furrow/fieldlog/live_feed.hpp"
#include "furrow/fieldlog/run_recorder.hpp"
#include "furrow/outputs/output.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::fieldlog {

class FieldLogger {
 public:
  // Takes the database's and the journal folder's locks (one daemon each: a second gets an
  // error naming the holder's pid) and checks the database (quick_check, or integrity_check
  // with cfg.integrity_check) before anything is written to it.
  FieldLogger(boost::asio::io_context& io, LoggerConfig cfg);
  ~FieldLogger();

  // Recovers runs left open by a crash, opens a new journal, starts the source and timers.
  void start();
  void stop();

  store::RunRow start_run(const StartRunRequest& req);
  store::RunRow stop_run(std::int64_t run_id);
  std::optional<std::int64_t> open_run() const { return recorder_.open_id(); }
  nlohmann::json status() const;
  // A run's samples so far: the committed ones from the store, and for the open run those still
  // pending after them (so nothing the live stream has sent is missing).
  std::vector<decoder::Sample> run_samples(std::int64_t run_id);
  store::RunStore& store() { return store_; }
  const LoggerConfig& config() const { return cfg_; }

  // Called on the io thread once a stopped run is stored (state complete), with its row.
  using RunFinishedHandler = std::function<void(const store::RunRow&)>;
  void on_run_finished(RunFinishedHandler h) { on_run_finished_ = std::move(h); }

  // An output (outputs/output.hpp): called on the io thread with every sample right after it
  // is committed to SQLite (not decimated like the live view), the run events and the decode
  // counters once a second; its status is /api/status "outputs".NAME. It must outlive the logger.
  void add_output(const std::string& name, outputs::Output& out) { outputs_.emplace_back(name, &out); }

  using LiveHandler = LiveFeed::Handler;
  int subscribe(LiveHandler h) { return live_.subscribe(std::move(h)); }
  void unsubscribe(int id) { live_.unsubscribe(id); }

  // Feeds bytes as if a source delivered them (used by the source callback; public for tests).
  void on_chunk(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival);

 private:
  void on_status(const daq::SourceStatus& s);
  void log_link_change(const daq::SourceStatus& s, bool was_up);
  void schedule_commit();
  void schedule_flush();
  void schedule_rates();
  void recover_interrupted_runs();

  boost::asio::io_context& io_;
  LoggerConfig cfg_;
  ProcessLock db_lock_, journal_lock_;  // before the store: nothing is opened unlocked
  decoder::FrameLayout layout_;
  decoder::Calibration calibration_;
  decoder::HitchGeometry geometry_;
  store::RunStore store_;
  JournalGuard journal_;
  std::unique_ptr<daq::Source> source_;
  daq::SourceStatus source_status_;
  // The link problem last written to stderr: each is logged once, not at every retry.
  std::string logged_link_problem_;

  decoder::Pipeline stream_;                 // every byte: the link counters, and the live view between runs (no tare)
  std::vector<decoder::Sample> samples_;     // scratch for the stream's samples
  OutputList outputs_;
  RunRecorder recorder_;                     // the open run
  LiveFeed live_;

  boost::asio::steady_timer commit_timer_, flush_timer_, rate_timer_;
  bool stopping_ = false;

  // Rates over the last second.
  std::uint64_t bytes_at_tick_ = 0, frames_at_tick_ = 0;
  double bytes_per_s_ = 0, frames_per_s_ = 0;
  std::optional<daq::Clock::time_point> last_byte_at_;

  std::vector<std::string> recovered_;
  RunFinishedHandler on_run_finished_;
};

}  // namespace furrow::fieldlog
