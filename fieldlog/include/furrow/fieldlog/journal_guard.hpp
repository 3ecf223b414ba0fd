#pragma once
// The field logger's raw journal (daq/journal.hpp) and its health: every chunk is appended
// before it is parsed, flushed and fdatasync'ed by the logger's timer. A failed write or sync
// stays reported until a sync succeeds (appends only reach stdio's buffer, so an append that
// returns proves nothing); what is lost meanwhile is counted, and told to on_loss, so that the
// open run can record its hole.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "furrow/daq/journal.hpp"
#include "furrow/daq/source.hpp"

namespace furrow::fieldlog {

class JournalGuard {
 public:
  using LossHandler = std::function<void(const daq::JournalWriteError&, daq::Clock::time_point)>;
  using RecoveredHandler = std::function<void(daq::Clock::time_point)>;

  // A new journal in `dir`, named by the time and the daemon's pid.
  void open(const std::filesystem::path& dir);
  // The journal, or nullptr before open().
  const daq::JournalWriter* writer() const { return writer_.get(); }

  // Appends one chunk; a failed write is counted and reported (never thrown).
  void append(daq::Clock::time_point arrival, std::span<const std::uint8_t> bytes);
  // fflush + fdatasync, and the health that follows from it.
  void flush();

  // After a failed write or sync has been counted (records_lost may be 0: a sync).
  void on_loss(LossHandler h) { on_loss_ = std::move(h); }
  // When a sync succeeds after a failure.
  void on_recovered(RecoveredHandler h) { on_recovered_ = std::move(h); }

  // /api/status "journal": path, bytes, error, failing_since, chunks_lost, bytes_lost.
  nlohmann::json status() const;

 private:
  void failed(const daq::JournalWriteError& e, daq::Clock::time_point at);
  void synced(daq::Clock::time_point at);

  std::unique_ptr<daq::JournalWriter> writer_;
  std::string error_;  // empty: writing fine
  std::optional<daq::Clock::time_point> failing_since_;
  std::uint64_t chunks_lost_ = 0, bytes_lost_ = 0;  // over the daemon's life
  LossHandler on_loss_;
  RecoveredHandler on_recovered_;
};

}  // namespace furrow::fieldlog
