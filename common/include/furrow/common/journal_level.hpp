#pragma once
// The level prefix journald reads at the start of a line on stderr or stdout (sd-daemon(3)):
// "<N>" (syslog level N: 3 error, 4 warning, 5 notice, 6 info) when systemd connected the
// stream to the journal (it sets JOURNAL_STREAM), else "" (a terminal does not want them).
#include <cstdlib>

namespace furrow {

inline const char* journal_prefix(int level) {
  static const bool journal = [] {
    const char* j = std::getenv("JOURNAL_STREAM");
    return j && *j;
  }();
  if (!journal) return "";
  switch (level) {
    case 3: return "<3>";
    case 4: return "<4>";
    case 5: return "<5>";
    default: return "<6>";
  }
}

}  // namespace furrow
