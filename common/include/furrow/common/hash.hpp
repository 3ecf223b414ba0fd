#pragma once
// A stable content hash for cache keys and job identity: FNV-1a 64 as 16 hex digits. Not for
// security; the same bytes give the same hash on every platform and run.
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace furrow {

inline std::string fnv1a_hex(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace furrow
