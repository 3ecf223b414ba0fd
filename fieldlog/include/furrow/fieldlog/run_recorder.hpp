#pragma once
// The open run of the field logger: its own decoder pipeline (with the tare), its samples
// streamed into the store through a SampleAppender (committed by the logger's timer, with the
// run's counters, in one transaction, then handed to the outputs), its gaps and journal
// losses, and at the stop its summary, made from what the appender kept as the run went.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/daq/journal.hpp"
#include "furrow/daq/source.hpp"
#include "furrow/decoder/pipeline.hpp"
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

// The outputs (outputs/output.hpp) by name, as the logger holds them.
using OutputList = std::vector<std::pair<std::string, outputs::Output*>>;
void emit(const OutputList& outputs, const outputs::RunEvent& e);

// What the runs are decoded with (the logger's files).
struct RunFiles {
  const decoder::FrameLayout& layout;
  const decoder::Calibration& calibration;
  const decoder::HitchGeometry& geometry;
  std::string source;  // the source's URI, "none" without one
};

class RunRecorder {
 public:
  RunRecorder(store::RunStore& store, RunFiles files, double gap_threshold_s, const OutputList& outputs);

  std::optional<std::int64_t> open_id() const { return run_ ? std::optional(run_->id) : std::nullopt; }
  // Creates the run (state open; its journal span from the journal's end) and tells the
  // outputs. Throws RequestError(409) while a run is open.
  store::RunRow start(const StartRunRequest& req, const daq::JournalWriter* journal);
  // The open run's share of a chunk: a gap first if the link dropped or was silent for longer
  // than the threshold (`link_error` says why), then the decoded samples, which are returned
  // (valid until the next call).
  std::span<const decoder::Sample> feed(std::span<const std::uint8_t> bytes, daq::Clock::time_point arrival,
                                        const std::string& link_error);
  void link_dropped() {
    if (run_) run_->link_dropped = true;
  }
  // The pending samples and the counters in one transaction, then to the outputs; on failure
  // they stay pending (and in the journal) and store_error() says why.
  void commit();

  // The journal misses bytes of the open run (e.records_lost > 0): its loss in the store.
  void journal_lost(const daq::JournalWriteError& e, daq::Clock::time_point at);
  // The journal writes again: the open run's loss ends.
  void journal_recovered(daq::Clock::time_point at);

  // The stop, before the journal's last flush: the run's last samples decoded and committed.
  // Throws RequestError 404 (no such run), 409 (not open) or 503 (the samples cannot be stored).
  void end_input(std::int64_t run_id, const std::string& link_error);
  // ... and after it: the journal loss closed, the summary and the journal span stored (state
  // complete), the outputs told. Returns the run's row.
  store::RunRow finish(const daq::JournalWriter* journal);

  // The open run's samples decoded but not yet committed (empty for any other run): what the
  // store does not have yet, in order after what it has.
  std::span<const decoder::Sample> pending(std::int64_t run_id) const {
    if (!run_ || run_->id != run_id) return {};
    return run_->samples.pending();
  }

  const std::string& store_error() const { return store_error_; }
  // /api/status "open_run": null, or id, samples, committed, tare_done, counters.
  nlohmann::json status() const;

 private:
  struct OpenRun {
    OpenRun(store::RunStore& store, std::int64_t run_id, outputs::RunContext ctx, decoder::Pipeline p)
        : id(run_id), context(ctx), pipeline(std::move(p)), samples(store, run_id, 1024, true) {}
    std::int64_t id;
    outputs::RunContext context;            // what the outputs are told of it
    decoder::Pipeline pipeline;             // the run's own decoder and tare
    store::SampleAppender samples;          // pending: decoded, not yet committed
    std::optional<daq::Clock::time_point> last_chunk_at;
    bool link_dropped = false;              // the source went down since the last chunk
    std::optional<store::JournalLoss> journal_loss;  // open while the journal misses this run's bytes
  };
  void add_gap(const store::Gap& g, daq::Clock::time_point at);
  void close_journal_loss(daq::Clock::time_point at);
  void store_failed(const Error& e, bool note);

  store::RunStore& store_;
  RunFiles files_;
  double gap_threshold_s_;
  const OutputList& outputs_;
  std::optional<OpenRun> run_;
  std::string store_error_;
};

}  // namespace furrow::fieldlog
