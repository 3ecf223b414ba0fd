#pragma once
// Field runs and their samples in one SQLite file.
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"
#include "furrow/store/sqlite.hpp"

namespace furrow::store {

struct SoilNotes {
  std::optional<double> moisture_pct;
  std::optional<double> porosity;
  std::optional<std::string> texture;
  std::optional<std::string> notes;
};

// A run's life: open while it is logged, complete when stopped, interrupted when the daemon
// died with it open (recovered from the journal at the next start). Stored by name.
enum class RunState { open, complete, interrupted };
const char* run_state_name(RunState s);
RunState run_state_from_name(std::string_view name);  // throws furrow::Error for another name
// Against a stored or documented name ("open"), as the JSON and the tests say it.
inline bool operator==(RunState s, std::string_view name) { return name == run_state_name(s); }
std::ostream& operator<<(std::ostream& os, RunState s);

// What is known when a run starts.
struct RunInfo {
  std::string name;
  std::string source;             // "file:PATH", "serial:///dev/ttyUSB0", ...
  double depth_setpoint_mm = 0;
  double speed_setpoint_mps = 0;
  int repeat = 1;
  SoilNotes soil;
  nlohmann::json layout, calibration, geometry;
  // When the run started, as utc_iso8601 writes it; empty: now (a run logged live). An import
  // sets it from --started-at or the file.
  std::string started_at;
};

// What is known when it ends.
struct RunSummary {
  decoder::DecodeCounters counters;
  std::array<double, 3> tare_zero_counts{};
  std::int64_t sample_count = 0;
  double duration_s = 0;
  std::optional<double> mean_draft_n;      // steady-state mean over the steady window
  std::optional<double> steady_start_s;    // the window: MSER-5's, or set by hand
  std::optional<double> steady_end_s;      // (automatic: up to the last sample)
  bool steady_manual = false;              // the window was set by hand (schema v4)
  std::optional<double> draft_stddev_n;
  std::optional<double> draft_peak_to_peak_n;
};

// Where a live run's bytes are in the raw journal (offsets of whole records).
struct JournalSpan {
  std::string path;
  std::int64_t start = 0;
  std::optional<std::int64_t> end;  // absent while the run is open
};

// A link outage while a run was open.
struct Gap {
  std::int64_t id = 0;
  std::string started_at, ended_at;
  double duration_s = 0;
  std::int64_t frames_lost = 0;
  std::string reason;
  nlohmann::json to_json() const;
};

// A stretch of a live run whose bytes did not reach the raw journal (a full disk, a failed
// sync): they were decoded and stored, but a rebuild from the journal cannot see them.
struct JournalLoss {
  std::int64_t id = 0;
  std::string started_at, ended_at;  // ended_at empty while the journal still fails
  std::int64_t journal_offset = 0;   // where in the journal the missing records would be
  std::int64_t chunks = 0, bytes = 0;
  std::string error;
  nlohmann::json to_json() const;
};

struct RunRow {
  std::int64_t id = 0;
  RunState state = RunState::open;
  std::string started_at, ended_at;
  RunInfo info;
  RunSummary summary;
  std::optional<JournalSpan> journal;
  std::optional<double> tare_window_s;
  nlohmann::json to_json() const;
};

// A steady-state window set by hand, in the run's sample time t_s.
struct SteadyWindow {
  double start_s = 0, end_s = 0;
};

// The schema, one migration per version (docs/store.md).
const std::vector<std::string_view>& migrations();

// How much RunStore checks a file before it migrates and writes to it.
enum class StoreCheck { none, quick, full };

class RunStore {
 public:
  // With a check, a damaged file is refused (furrow::Error naming it, the problems found, and
  // the way to recover) before anything is written to it.
  explicit RunStore(const std::filesystem::path& db_path, StoreCheck check = StoreCheck::none);
  sql::Database& db() { return db_; }

  std::int64_t create_run(const RunInfo& info, RunState state = RunState::open);
  void append_samples(std::int64_t run_id, std::span<const decoder::Sample> samples);
  void finish_run(std::int64_t run_id, const RunSummary& summary, RunState state = RunState::complete);
  void delete_run(std::int64_t run_id);
  // Replaces a run's samples (redecode, crash recovery); call inside a transaction.
  void delete_samples(std::int64_t run_id);
  // While a run is being logged: its counters and sample count so far.
  void update_progress(std::int64_t run_id, const decoder::DecodeCounters& counters, std::int64_t sample_count);
  void set_journal(std::int64_t run_id, const JournalSpan& span);
  void set_tare_window(std::int64_t run_id, double window_s);
  // An import's start, read from the file after the run was made (utc_iso8601's text).
  void set_started_at(std::int64_t run_id, const std::string& started_at);
  // After a redecode with other files: what the samples were decoded with now.
  void set_config_json(std::int64_t run_id, const nlohmann::json& layout, const nlohmann::json& calibration,
                       const nlohmann::json& geometry);
  void set_state(std::int64_t run_id, RunState state);
  std::int64_t add_gap(std::int64_t run_id, const Gap& gap);
  std::vector<Gap> gaps(std::int64_t run_id);
  // Journal losses (schema v5): add one when the journal starts failing, update it as more
  // chunks miss it and when it writes again.
  std::int64_t add_journal_loss(std::int64_t run_id, const JournalLoss& loss);
  void update_journal_loss(const JournalLoss& loss);
  std::vector<JournalLoss> journal_losses(std::int64_t run_id);
  std::vector<std::int64_t> runs_in_state(RunState state);

  std::vector<RunRow> list_runs();
  std::optional<RunRow> get_run(std::int64_t run_id);
  std::vector<decoder::Sample> samples(std::int64_t run_id);
  // Only the sample times and the draft, in sequence order (what charts and windows need).
  void draft_series(std::int64_t run_id, std::vector<double>& t_s, std::vector<double>& draft_n);

  // Sets a finished run's steady-state window by hand: its mean, spread and range are
  // recomputed from the samples with start_s <= t_s <= end_s; std::nullopt goes back to the
  // automatic MSER-5 window. A window set by hand survives a redecode. Throws furrow::Error
  // when the window holds fewer than kMinSteadySamples samples.
  static constexpr std::size_t kMinSteadySamples = 10;
  void set_steady_window(std::int64_t run_id, const std::optional<SteadyWindow>& window);

 private:
  sql::Database db_;
  sql::Statement insert_sample_;
};

// Summary statistics of a run's samples: steady state by MSER-5 on the draft.
RunSummary summarise(std::span<const decoder::Sample> samples, const decoder::DecodeCounters& counters,
                     const std::array<double, 3>& tare_zero_counts);

// Appends one run's samples to the store in batches, inside the caller's transaction, and
// keeps only what MSER-5 needs in memory (the drafts' batch means of 5: 1.6 bytes a sample);
// the summary's window statistics are then read back from the store. So a recording of hours
// never sits in memory, and the summary is the one summarise() gives for the same samples.
// With keep_drafts (a run logged live) the drafts stay in memory too (8 bytes a sample, and
// the time of every fifth), and the summary is made from them without reading the run back.
class SampleAppender {
 public:
  SampleAppender(RunStore& store, std::int64_t run_id, std::size_t batch = 8192, bool keep_drafts = false);
  // Where the decoder's stages put new samples; call flush_if_full() after each push.
  std::vector<decoder::Sample>& pending() { return pending_; }
  const std::vector<decoder::Sample>& pending() const { return pending_; }
  void flush_if_full() {
    if (pending_.size() >= batch_) flush();
  }
  void flush() {
    write();
    written();
  }
  // flush() in two steps, for a caller whose transaction can still fail after the samples are
  // written: write() puts the pending samples in the store; once the transaction is committed,
  // written() counts them in the summary and clears them (until then they stay pending).
  void write();
  void written();
  std::int64_t count() const { return appended_ + static_cast<std::int64_t>(pending_.size()); }
  std::int64_t appended() const { return appended_; }
  // Of everything appended (flushes first).
  RunSummary summary(const decoder::DecodeCounters& counters, const std::array<double, 3>& tare_zero_counts);

 private:
  void window_from_store(RunSummary& s, std::size_t start);
  void window_from_memory(RunSummary& s, std::size_t start) const;

  RunStore& store_;
  std::int64_t run_id_;
  std::size_t batch_;
  bool keep_drafts_;
  std::vector<decoder::Sample> pending_;
  std::int64_t appended_ = 0;
  double first_t_ = 0, last_t_ = 0;
  std::vector<double> batch_means_;
  double batch_sum_ = 0;
  int in_batch_ = 0;
  std::vector<double> drafts_, batch_start_t_;  // with keep_drafts
};

}  // namespace furrow::store
