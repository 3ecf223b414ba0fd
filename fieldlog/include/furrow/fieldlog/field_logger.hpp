#pragma once
// The laptop beside the field: one source, the raw journal, the decoder pipeline, the run
// store, and the live feed. Everything runs on one io_context thread; HTTP handlers call in
// on that same thread.
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "furrow/common/process_lock.hpp"
#include "furrow/common/request_error.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/daq/source.hpp"
#include "furrow/decoder/pipeline.hpp"
#include "furrow/decoder/sample.hpp"
#include "furrow/fieldlog/config.hpp"
#include "furrow/outputs/output.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::fieldlog {

struct StartRunRequest {
  double depth_setpoint_mm = 0;
  double speed_setpoint_mps = 0;
  int repeat = 1;
  std::string name;
  store::SoilNotes soil;
  std::optional<double> tare_window_s;  // implement lifted for this long at the start
  static StartRunRequest from_json(const nlohmann::json& j);  // throws RequestError(400)
};

struct LiveSample {
  std::optional<std::int64_t> run_id;
  decoder::Sample sample;
  std::int64_t arrival_unix_us = 0;  // when the chunk that completed it arrived
  std::string to_json() const;
};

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
  std::optional<std::int64_t> open_run() const { return run_ ? std::optional(run_->id) : std::nullopt; }
  nlohmann::json status() const;
  store::RunStore& store() { return store_; }
  const LoggerConfig& config() const { return cfg_; }

  // Called on the io thread once a stopped run is stored (state complete), with its row.
  using RunFinishedHandler = std::function<void(const store::RunRow&)>;
  void on_run_finished(RunFinishedHandler h) { on_run_finished_ = std::move(h); }

  // An output (outputs/output.hpp): called on the io thread with every sample right after it
  // is committed to SQLite (not decimated like the live view), the run events and the decode
  // counters once a second; its status is /api/status "outputs".NAME. It must outlive the logger.
  void add_output(const std::string& name, outputs::Output& out) { outputs_.emplace_back(name, &out); }

  using LiveHandler = std::function<void(const LiveSample&)>;
  int subscribe(LiveHandler h);
  void unsubscribe(int id);

  // Feeds bytes as if a source delivered them (used by the source callback; public for tests).
  void on_chunk(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival);

 private:
  struct OpenRun {
    std::int64_t id;
    outputs::RunContext context;            // what the outputs are told of it
    decoder::Pipeline pipeline;             // the run's own decoder and tare
    std::vector<decoder::Sample> pending;   // decoded, not yet committed
    std::int64_t committed = 0;
    std::optional<daq::Clock::time_point> last_chunk_at;
    bool link_dropped = false;              // the source went down since the last chunk
    std::optional<store::JournalLoss> journal_loss;  // open while the journal misses this run's bytes
  };

  // The journal's health: a failed write or sync stays reported until a sync succeeds
  // (appends only reach stdio's buffer, so an append that returns proves nothing).
  struct JournalHealth {
    std::string error;                            // empty: writing fine
    std::optional<daq::Clock::time_point> failing_since;
    std::uint64_t chunks_lost = 0, bytes_lost = 0;  // over the daemon's life
  };
  void flush_journal();  // fflush + fdatasync, and the health that follows from it
  void journal_failed(const daq::JournalWriteError& e, daq::Clock::time_point at);
  void journal_synced(daq::Clock::time_point at);
  void close_journal_loss(OpenRun& r, daq::Clock::time_point at);

  void on_status(const daq::SourceStatus& s);
  void commit_pending();
  void publish(const decoder::Sample& s, std::optional<std::int64_t> run_id, daq::Clock::time_point arrival);
  void schedule_commit();
  void schedule_flush();
  void schedule_rates();
  void recover_interrupted_runs();
  void note_error(const std::string& where, const std::string& what);
  void emit(const outputs::RunEvent& e);

  boost::asio::io_context& io_;
  LoggerConfig cfg_;
  ProcessLock db_lock_, journal_lock_;  // before the store: nothing is opened unlocked
  decoder::FrameLayout layout_;
  decoder::Calibration calibration_;
  decoder::HitchGeometry geometry_;
  store::RunStore store_;
  std::unique_ptr<daq::JournalWriter> journal_;
  std::unique_ptr<daq::Source> source_;
  daq::SourceStatus source_status_;

  decoder::Pipeline stream_;                 // every byte: the link counters, and the live view between runs (no tare)
  std::vector<decoder::Sample> samples_;     // scratch for the stream's samples
  std::optional<OpenRun> run_;

  boost::asio::steady_timer commit_timer_, flush_timer_, rate_timer_;
  bool stopping_ = false;

  // Rates over the last second.
  std::uint64_t bytes_at_tick_ = 0, frames_at_tick_ = 0;
  double bytes_per_s_ = 0, frames_per_s_ = 0;
  std::optional<daq::Clock::time_point> last_byte_at_;

  JournalHealth journal_health_;
  std::string store_error_;
  std::vector<std::string> recovered_;

  RunFinishedHandler on_run_finished_;
  std::vector<std::pair<std::string, outputs::Output*>> outputs_;
  std::map<int, LiveHandler> subscribers_;
  int next_subscriber_ = 1;
  double last_live_t_ = -1e300;
  std::optional<std::int64_t> last_live_run_;
};

}  // namespace furrow::fieldlog
