#pragma once
// The field logger's configuration: its keys of `furrow serve`'s config file (docs/config.md),
// which app/ composes with the other rooms' (app/config_files.hpp).
#include <string>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/daq/source.hpp"

namespace furrow::fieldlog {

struct LoggerConfig {
  std::string source;                  // a source URI; empty: no source (API and report only)
  std::string database = "furrow.db";
  std::string journal_dir = "journal";
  std::string layout, calibration, geometry;  // files; empty: built in
  double default_depth_mm = 220;       // geometry used for the live view between runs
  int commit_interval_ms = 500;        // samples reach SQLite at least this often
  int journal_flush_interval_ms = 1000;
  double live_max_rate_hz = 50;
  double gap_threshold_s = 1.0;        // silence longer than this inside a run is a gap
  daq::ReconnectPolicy reconnect;
  bool integrity_check = false;        // at start, PRAGMA integrity_check instead of quick_check

  // The logger's keys of `daemon` (the config file's object; its other keys are the other
  // rooms'), over what is set; throws furrow::Error naming the file and the field.
  void read(const JsonObject& daemon);
  // Throws unless the settings are in range (after the command line's flags are applied).
  void validate(const std::string& where) const;
  // Adds the logger's keys to `out`.
  void to_json(nlohmann::json& out) const;
};

}  // namespace furrow::fieldlog
