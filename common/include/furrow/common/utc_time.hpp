#pragma once
// The one UTC time formatter: every time furrow writes (runs, gaps, jobs, the link's state,
// journal file names) is ISO 8601 in UTC, from here.
#include <chrono>
#include <string>

namespace furrow {

enum class TimeFormat {
  seconds,  // 2026-12-14T00:31:07Z
  millis,   // 2026-12-14T00:31:07.498Z
  compact,  // 20261214T003107Z (file names)
};

std::string utc_iso8601(std::chrono::system_clock::time_point t, TimeFormat f = TimeFormat::seconds);
inline std::string utc_now_iso8601(TimeFormat f = TimeFormat::seconds) {
  return utc_iso8601(std::chrono::system_clock::now(), f);
}

}  // namespace furrow
