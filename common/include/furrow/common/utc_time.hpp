#pragma once
// The one UTC time formatter: every time furrow writes (runs, gaps, jobs, the link's state,
// journal file names) is ISO 8601 in UTC, from here.
#include <chrono>
#include <cstdint>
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
// Microseconds since 1970-01-01T00:00:00Z of a time this file writes ("...:07Z" or
// "...:07.498Z"); -1 if the text is not one.
std::int64_t utc_iso8601_to_unix_us(const std::string& text);

// Such a time for a reader, to the second: in the local time zone (TZ, as localtime_r has it)
// "2026-12-14 01:31:07", with `zone` its abbreviation after (" CET"); in UTC
// "2026-12-14 00:31:07 UTC". The text unchanged if it is not a time this file writes.
std::string local_time_text(const std::string& iso_utc, bool zone = true);
std::string utc_time_text(const std::string& iso_utc);

}  // namespace furrow
