#include "furrow/fieldlog/config.hpp"

namespace furrow::fieldlog {

void LoggerConfig::read(const JsonObject& o) {
  source = o.string_or("source", source);
  database = o.string_or("database", database);
  journal_dir = o.string_or("journal_dir", journal_dir);
  layout = o.string_or("layout", layout);
  calibration = o.string_or("calibration", calibration);
  geometry = o.string_or("geometry", geometry);
  default_depth_mm = o.number_or("default_depth_mm", default_depth_mm);
  commit_interval_ms = static_cast<int>(o.integer_in("commit_interval_ms", commit_interval_ms, 10, 1000));
  journal_flush_interval_ms = static_cast<int>(o.integer_in("journal_flush_interval_ms", journal_flush_interval_ms, 10, 1000));
  live_max_rate_hz = o.number_or("live_max_rate_hz", live_max_rate_hz);
  gap_threshold_s = o.number_or("gap_threshold_s", gap_threshold_s);
  integrity_check = o.boolean_or("integrity_check", integrity_check);
  if (auto r = o.optional_object("reconnect")) {
    r->only({"initial_ms", "max_ms", "factor"});
    reconnect.initial = std::chrono::milliseconds(r->integer_in("initial_ms", reconnect.initial.count(), 1, 3'600'000));
    reconnect.max = std::chrono::milliseconds(r->integer_in("max_ms", reconnect.max.count(), 1, 3'600'000));
    reconnect.factor = r->number_or("factor", reconnect.factor);
  }
}

void LoggerConfig::validate(const std::string& where) const {
  auto bad = [&](const char* key, const std::string& what) { throw Error(where + ": field '" + key + "': " + what); };
  if (commit_interval_ms < 10 || commit_interval_ms > 1000) bad("commit_interval_ms", "must be 10..1000");
  if (journal_flush_interval_ms < 10 || journal_flush_interval_ms > 1000) bad("journal_flush_interval_ms", "must be 10..1000");
  if (live_max_rate_hz <= 0 || live_max_rate_hz > 1000) bad("live_max_rate_hz", "must be in (0, 1000]");
  if (!(gap_threshold_s > 0 && gap_threshold_s <= 86400)) bad("gap_threshold_s", "must be in (0, 86400]");
  if (!(default_depth_mm >= 1 && default_depth_mm <= 2000)) bad("default_depth_mm", "must be 1..2000");
  if (database.empty()) bad("database", "must not be empty");
  if (journal_dir.empty()) bad("journal_dir", "must not be empty");
  if (reconnect.initial.count() <= 0 || reconnect.max < reconnect.initial || !(reconnect.factor >= 1.0 && reconnect.factor <= 100))
    bad("reconnect", "needs 0 < initial_ms <= max_ms and factor >= 1");
}

void LoggerConfig::to_json(nlohmann::json& out) const {
  out["source"] = source;
  out["database"] = database;
  out["journal_dir"] = journal_dir;
  out["layout"] = layout;
  out["calibration"] = calibration;
  out["geometry"] = geometry;
  out["default_depth_mm"] = default_depth_mm;
  out["commit_interval_ms"] = commit_interval_ms;
  out["journal_flush_interval_ms"] = journal_flush_interval_ms;
  out["live_max_rate_hz"] = live_max_rate_hz;
  out["gap_threshold_s"] = gap_threshold_s;
  out["integrity_check"] = integrity_check;
  out["reconnect"] = {{"initial_ms", reconnect.initial.count()}, {"max_ms", reconnect.max.count()}, {"factor", reconnect.factor}};
}

}  // namespace furrow::fieldlog
