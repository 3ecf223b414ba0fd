#pragma once
// The one UTC time formatter: every time furrow writes (runs, gaps, jobs, the link's state,
// journal file names) is ISO 8601 in UTC, from here.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace furrow {

enum class TimeFormat {
  seconds,  // 2026-12-14T00:31:07Z
  millis,   // 2026-12-14T00:31:07.498Z
  micros,   // 2026-12-14T00:31:07.498123Z (the CSV export's t_utc)
  compact,  // 20261214T003107Z (file names)
};

std::string utc_iso8601(std::chrono::system_clock::time_point t, TimeFormat f = TimeFormat::seconds);
inline std::string utc_now_iso8601(TimeFormat f = TimeFormat::seconds) {
  return utc_iso8601(std::chrono::system_clock::now(), f);
}
// Microseconds since 1970-01-01T00:00:00Z of a time this file writes ("...:07Z" or
// "...:07.498Z"); -1 if the text is not one.
std::int64_t utc_iso8601_to_unix_us(const std::string& text);

// Microseconds since the epoch as utc_iso8601 writes them (micros: "...:07.498123Z").
std::string utc_iso8601_us(std::int64_t unix_us, TimeFormat f = TimeFormat::micros);

// A date and time as people and loggers write it: "2026-04-14T10:31:02Z", a space for the T,
// a fraction of up to 6 digits (more are cut), then "Z", "+02:00", "-0130", "+02" or nothing;
// or the date as "14.04.2026". A time with no zone is in the local time zone (TZ, as mktime
// has it) if `local_if_no_zone`, else refused. Microseconds since the epoch, or nullopt for text
// that is not such a time; `had_zone` (if given) says whether it named its zone.
std::optional<std::int64_t> parse_date_time_us(std::string_view text, bool local_if_no_zone, bool* had_zone = nullptr);

// Such a time for a reader, to the second: in the local time zone (TZ, as localtime_r has it)
// "2026-12-14 01:31:07", with `zone` its abbreviation after (" CET"); in UTC
// "2026-12-14 00:31:07 UTC". The text unchanged if it is not a time this file writes.
std::string local_time_text(const std::string& iso_utc, bool zone = true);
std::string utc_time_text(const std::string& iso_utc);

}  // namespace furrow
