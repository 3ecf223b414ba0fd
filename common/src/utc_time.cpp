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
    case TimeFormat::micros:
      std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                    tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(us - secs * 1000000));
      break;
    case TimeFormat::compact:
      std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                    tm.tm_hour, tm.tm_min, tm.tm_sec);
      break;
  }
  return buf;
}

std::string utc_iso8601_us(std::int64_t unix_us, TimeFormat f) {
  return utc_iso8601(std::chrono::system_clock::time_point(std::chrono::microseconds(unix_us)), f);
}

}  // namespace furrow

namespace furrow {

namespace {
// A calendar date and time of day as the std::tm that timegm and mktime read.
std::tm civil_tm(int y, int mo, int d, int h, int mi, int s) {
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = s;
  return tm;
}
}  // namespace

std::int64_t utc_iso8601_to_unix_us(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0, n = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &y, &mo, &d, &h, &mi, &s, &n) != 6) return -1;
  std::int64_t us = 0;
  std::size_t at = std::size_t(n);
  if (at < text.size() && text[at] == '.') {  // fraction: up to microseconds
    std::int64_t scale = 100000;
    for (++at; at < text.size() && text[at] >= '0' && text[at] <= '9'; ++at) {
      us += scale * (text[at] - '0');
      scale /= 10;
    }
  }
  if (at + 1 != text.size() || text[at] != 'Z') return -1;
  std::tm tm = civil_tm(y, mo, d, h, mi, s);
  const std::time_t t = timegm(&tm);
  return std::int64_t(t) * 1000000 + us;
}

}  // namespace furrow

namespace furrow {
namespace {

// `f` is "%Y-%m-%d %H:%M:%S" with or without a zone; `local` through localtime_r, else gmtime_r.
std::string readable(const std::string& iso_utc, bool local, const char* f) {
  const std::int64_t us = utc_iso8601_to_unix_us(iso_utc);
  if (us < 0) return iso_utc;
  const std::time_t t = static_cast<std::time_t>(us / 1000000);
  std::tm tm{};
  if (local) {
    tzset();  // localtime_r need not read TZ again by itself
    localtime_r(&t, &tm);
  } else {
    gmtime_r(&t, &tm);
  }
  char buf[96];
  const std::size_t n = std::strftime(buf, sizeof buf, f, &tm);
  return n == 0 ? iso_utc : std::string(buf, n);
}

}  // namespace

std::string local_time_text(const std::string& iso_utc, bool zone) {
  return readable(iso_utc, true, zone ? "%Y-%m-%d %H:%M:%S %Z" : "%Y-%m-%d %H:%M:%S");
}

std::string utc_time_text(const std::string& iso_utc) { return readable(iso_utc, false, "%Y-%m-%d %H:%M:%S UTC"); }

}  // namespace furrow

namespace furrow {
namespace {

// Reads `n` digits at `at` into `v`; false if they are not all there.
bool digits(std::string_view t, std::size_t& at, int n, int& v) {
  v = 0;
  for (int i = 0; i < n; ++i, ++at) {
    if (at >= t.size() || t[at] < '0' || t[at] > '9') return false;
    v = v * 10 + (t[at] - '0');
  }
  return true;
}

bool expect(std::string_view t, std::size_t& at, char c) {
  if (at >= t.size() || t[at] != c) return false;
  ++at;
  return true;
}

}  // namespace

std::optional<std::int64_t> parse_date_time_us(std::string_view t, bool local_if_no_zone, bool* had_zone) {
  std::size_t at = 0;
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
  if (t.size() >= 10 && t[2] == '.' && t[5] == '.') {  // 14.04.2026
    if (!digits(t, at, 2, d) || !expect(t, at, '.') || !digits(t, at, 2, mo) || !expect(t, at, '.') ||
        !digits(t, at, 4, y))
      return std::nullopt;
  } else if (!digits(t, at, 4, y) || !expect(t, at, '-') || !digits(t, at, 2, mo) || !expect(t, at, '-') ||
             !digits(t, at, 2, d)) {
    return std::nullopt;
  }
  if (at >= t.size() || (t[at] != 'T' && t[at] != ' ')) return std::nullopt;
  ++at;
  if (!digits(t, at, 2, h) || !expect(t, at, ':') || !digits(t, at, 2, mi) || !expect(t, at, ':') || !digits(t, at, 2, s))
    return std::nullopt;
  std::int64_t us = 0;
  if (at < t.size() && (t[at] == '.' || t[at] == ',')) {
    std::int64_t scale = 100000;
    std::size_t n = 0;
    for (++at; at < t.size() && t[at] >= '0' && t[at] <= '9'; ++at, ++n) {
      us += scale * (t[at] - '0');
      scale /= 10;
    }
    if (n == 0) return std::nullopt;
  }
  if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || s > 60) return std::nullopt;
  std::tm tm = civil_tm(y, mo, d, h, mi, s);
  std::int64_t offset_s = 0;
  bool zoned = true;
  if (at < t.size() && t[at] == 'Z') {
    ++at;
  } else if (at < t.size() && (t[at] == '+' || t[at] == '-')) {
    const int sign = t[at++] == '-' ? -1 : 1;
    int oh = 0, om = 0;
    if (!digits(t, at, 2, oh)) return std::nullopt;
    if (at < t.size()) {
      expect(t, at, ':');
      if (!digits(t, at, 2, om)) return std::nullopt;
    }
    if (oh > 23 || om > 59) return std::nullopt;
    offset_s = sign * (oh * 3600 + om * 60);
  } else {
    zoned = false;
  }
  if (at != t.size()) return std::nullopt;
  if (had_zone) *had_zone = zoned;
  std::int64_t secs = 0;
  if (zoned) {
    secs = std::int64_t(timegm(&tm)) - offset_s;
  } else {
    if (!local_if_no_zone) return std::nullopt;
    tzset();
    tm.tm_isdst = -1;
    const std::time_t lt = mktime(&tm);
    if (lt == std::time_t(-1)) return std::nullopt;
    secs = std::int64_t(lt);
  }
  return secs * 1000000 + us;
}

}  // namespace furrow
