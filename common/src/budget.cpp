#include "furrow/common/budget.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "furrow/common/error.hpp"

namespace furrow {

std::uint64_t memory_budget_bytes() {
  if (const char* e = std::getenv("FURROW_MEMORY_LIMIT"); e && *e) {
    char* end = nullptr;
    const double v = std::strtod(e, &end);
    double mult = 1;
    if (end && (*end == 'K' || *end == 'k')) mult = 1024.0;
    else if (end && (*end == 'M' || *end == 'm')) mult = 1024.0 * 1024;
    else if (end && (*end == 'G' || *end == 'g')) mult = 1024.0 * 1024 * 1024;
    if (v > 0 && std::isfinite(v * mult)) return static_cast<std::uint64_t>(v * mult);
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0) return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page);
  return std::uint64_t{8} << 30;  // unknown: assume a modest laptop
}

std::string format_bytes(double b) {
  static const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (b >= 1024 && u < 6) {
    b /= 1024;
    ++u;
  }
  char buf[48];
  if (!std::isfinite(b) || (u == 6 && b >= 1024)) return "more than any machine has";
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", b, units[u]);
  return buf;
}

void check_allocation(const std::string& where, const std::string& what, double count, double bytes_each) {
  const double need = count * bytes_each;
  const auto budget = static_cast<double>(memory_budget_bytes());
  if (std::isfinite(need) && need >= 0 && need <= budget) return;
  char n[48];
  std::snprintf(n, sizeof n, "%.4g", count);
  throw Error(where + ": " + n + " " + what + " would need " + format_bytes(need) + " (at " + format_bytes(bytes_each) +
              " each); this machine allows " + format_bytes(budget) +
              (std::getenv("FURROW_MEMORY_LIMIT") ? " (FURROW_MEMORY_LIMIT)" : " (its physical memory)"));
}

double checked_count(double ratio, double max, const std::string& where, const std::string& what) {
  if (std::isfinite(ratio) && ratio >= 0 && ratio <= max) return ratio;
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.4g %s, more than the %.4g allowed", ratio, what.c_str(), max);
  throw Error(where + ": would take " + buf);
}

}  // namespace furrow
