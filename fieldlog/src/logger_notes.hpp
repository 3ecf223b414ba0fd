#pragma once
// What the logger's parts share: the daemon's log line, and times as the store and the
// outputs write them.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "furrow/common/journal_level.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/daq/source.hpp"

namespace furrow::fieldlog::detail {

// On stderr, as an error for journald (`journalctl -u furrow -p err` lists them).
inline void note_error(const std::string& where, const std::string& what) {
  std::fprintf(stderr, "%sfurrow serve: %s: %s\n", journal_prefix(3), where.c_str(), what.c_str());
}
inline void note_info(const std::string& where, const std::string& what) {
  std::fprintf(stderr, "%sfurrow serve: %s: %s\n", journal_prefix(5), where.c_str(), what.c_str());
}
inline std::int64_t unix_us(daq::Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}
inline std::string iso(daq::Clock::time_point t) { return utc_iso8601(t, TimeFormat::millis); }

}  // namespace furrow::fieldlog::detail
