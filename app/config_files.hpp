#pragma once
// Loading the configuration files a command may be given, or the built-in defaults; and
// `furrow serve`'s config file (docs/config.md), composed of the rooms' own.
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/campaign/slurm_executor.hpp"
#include "furrow/campaign/study_config.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/decoder/calibration.hpp"
#include "furrow/decoder/frame_layout.hpp"
#include "furrow/decoder/hitch.hpp"
#include "furrow/fieldlog/config.hpp"
#include "furrow/outputs/registry.hpp"
#include "furrow/web/http_config.hpp"

namespace furrow::app {

inline decoder::FrameLayout layout_or_default(const std::string& path) {
  return path.empty() ? decoder::FrameLayout::builtin_default() : decoder::FrameLayout::load(path);
}
inline decoder::Calibration calibration_or_default(const std::string& path) {
  return path.empty() ? decoder::Calibration::builtin_default() : decoder::Calibration::load(path);
}
inline decoder::HitchGeometry geometry_or_default(const std::string& path) {
  return path.empty() ? decoder::HitchGeometry::builtin_default() : decoder::HitchGeometry::load(path);
}

// `furrow serve`'s configuration: one JSON object whose keys are the rooms': the logger's
// (fieldlog::LoggerConfig), the worker's and the study's with "executor" (campaign::StudyConfig),
// "http" (web::HttpServerConfig), and one section per output by its name (outputs/registry.hpp:
// "mqtt", "influxdb"). Unknown keys are errors naming the key.
struct ServeConfig : fieldlog::LoggerConfig, campaign::StudyConfig {
  web::HttpServerConfig http;
  // The configured outputs' sections by name: checked as the file is read, made at start.
  std::map<std::string, nlohmann::json> outputs;

  // Reads and validates; read() alone leaves the check to the caller, who may add settings
  // first (`furrow serve`: the flags, then a token from a credential or the environment).
  static ServeConfig from_json(const nlohmann::json& j, const std::string& where);
  static ServeConfig read(const nlohmann::json& j, const std::string& where);
  static ServeConfig load(const std::filesystem::path& path) { return from_json(read_json_file(path), path.string()); }
  // Throws unless the settings are consistent (token for a non-loopback address, ranges).
  void validate(const std::string& where) const;
  nlohmann::json to_json() const;
  // What the Slurm executor works with.
  campaign::SlurmExecutorConfig slurm_executor() const {
    return {executor, database, result_dir, worker_stale_after_s};
  }
};

namespace serve_config {

// The file's keys, in the order an unknown key's error lists them.
inline std::vector<std::string_view> keys() {
  std::vector<std::string_view> k = {
      "source", "database", "journal_dir", "http", "layout", "calibration", "geometry", "default_depth_mm",
      "commit_interval_ms", "journal_flush_interval_ms", "live_max_rate_hz", "gap_threshold_s", "reconnect",
      "queue_simulations", "sim_preset", "run_worker", "result_dir", "bed_cache_dir", "worker_threads",
      "worker_stale_after_s", "worker_upload_limit_mb", "checkpoint_every_s", "integrity_check", "soil_calibration"};
  for (const auto name : outputs::output_names()) k.push_back(name);
  k.push_back("executor");
  return k;
}

}  // namespace serve_config

inline ServeConfig ServeConfig::from_json(const nlohmann::json& j, const std::string& where) {
  ServeConfig c = read(j, where);
  c.validate(where);
  return c;
}

inline ServeConfig ServeConfig::read(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only(serve_config::keys());
  ServeConfig c;
  c.http = web::HttpServerConfig::from_config(o);
  c.LoggerConfig::read(o);
  c.StudyConfig::read(o);
  for (const auto name : outputs::output_names()) {
    if (!o.has(name)) continue;
    const std::string key(name);
    outputs::check_output(key, o.get(name), where);
    c.outputs[key] = o.get(name);
  }
  return c;
}

inline void ServeConfig::validate(const std::string& where) const {
  http.validate(where);
  LoggerConfig::validate(where);
  StudyConfig::validate(where);
}

inline nlohmann::json ServeConfig::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  LoggerConfig::to_json(out);
  out["http"] = http.to_json();
  StudyConfig::to_json(out);
  for (const auto name : outputs::output_names()) {
    const auto it = outputs.find(std::string(name));
    out[std::string(name)] = it == outputs.end() ? nlohmann::json(nullptr) : it->second;
  }
  return out;
}

}  // namespace furrow::app
