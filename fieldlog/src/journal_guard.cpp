#include "furrow/fieldlog/journal_guard.hpp"

#include <unistd.h>

#include "furrow/common/utc_time.hpp"
#include "logger_notes.hpp"

namespace furrow::fieldlog {

void JournalGuard::open(const std::filesystem::path& dir) {
  const std::string name =
      "journal-" + utc_now_iso8601(TimeFormat::compact) + "-" + std::to_string(static_cast<int>(getpid())) + ".frj";
  writer_ = std::make_unique<daq::JournalWriter>(std::filesystem::absolute(dir / name));
}

void JournalGuard::append(daq::Clock::time_point arrival, std::span<const std::uint8_t> bytes) {
  if (!writer_) return;
  try {
    writer_->append(detail::unix_us(arrival), bytes);
  } catch (const daq::JournalWriteError& e) {
    failed(e, arrival);
  }
}

void JournalGuard::flush() {
  if (!writer_) return;
  const auto now = daq::Clock::now();
  try {
    writer_->flush();
    synced(now);
  } catch (const daq::JournalWriteError& e) {
    failed(e, now);
  }
}

void JournalGuard::failed(const daq::JournalWriteError& e, daq::Clock::time_point at) {
  if (!failing_since_) {
    failing_since_ = at;
    detail::note_error("journal", std::string(e.what()) + " (decoding and storing go on; the journal misses these bytes)");
  }
  error_ = e.what();
  chunks_lost_ += e.records_lost;
  bytes_lost_ += e.bytes_lost;
  if (on_loss_) on_loss_(e, at);
}

void JournalGuard::synced(daq::Clock::time_point at) {
  if (!failing_since_) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "writing again after %.1f s; %llu chunks (%llu bytes) in all were not journaled",
                std::chrono::duration<double>(at - *failing_since_).count(),
                static_cast<unsigned long long>(chunks_lost_), static_cast<unsigned long long>(bytes_lost_));
  detail::note_error("journal", buf);
  error_.clear();
  failing_since_.reset();
  if (on_recovered_) on_recovered_(at);
}

nlohmann::json JournalGuard::status() const {
  return {{"path", writer_ ? writer_->path().string() : ""},
          {"bytes", writer_ ? writer_->size() : 0},
          {"error", error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(error_)},
          {"failing_since", failing_since_ ? nlohmann::json(detail::iso(*failing_since_)) : nlohmann::json(nullptr)},
          {"chunks_lost", chunks_lost_},
          {"bytes_lost", bytes_lost_}};
}

}  // namespace furrow::fieldlog
