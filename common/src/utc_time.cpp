#include "furrow/common/utc_time.hpp"

#include <cstdio>
#include <ctime>

namespace furrow {

std::string utc_iso8601(std::chrono::system_clock::time_point t, TimeFormat f) {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
  // Floor to the second, also before 1970 (the remainder stays in [0, 1 s)).
  const std::int64_t secs = us >= 0 ? us / 1000000 : (us - 999999) / 1000000;
  const auto ms = static_cast<int>((us - secs * 1000000) / 1000);
  const std::time_t tt = static_cast<std::time_t>(secs);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[96];  // room for any int the compiler can imagine in tm
  switch (f) {
    case TimeFormat::seconds:
      std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                    tm.tm_hour, tm.tm_min, tm.tm_sec);
      break;
    case TimeFormat::millis:
      std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                    tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
      break;
    case TimeFormat::compact:
      std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                    tm.tm_hour, tm.tm_min, tm.tm_sec);
      break;
  }
  return buf;
}

}  // namespace furrow
