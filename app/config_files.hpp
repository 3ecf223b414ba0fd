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
// (fieldlog::LoggerConfig), the worker's and the study's (fieldlog::ServeConfig's, which
// campaign/ reads), "http" (web::HttpServerConfig), one section per output by its name
// (outputs/registry.hpp: "mqtt", "influxdb"), and "executor" (campaign::ExecutorConfig).
// Unknown keys are errors naming the key.
struct ServeConfig : fieldlog::ServeConfig {
  web::HttpServerConfig http;
  // The configured outputs' sections by name: checked as the file is read, made at start.
  std::map<std::string, nlohmann::json> outputs;
  // "executor"; its type is also fieldlog::ServeConfig::executor's, for campaign/'s worker.
  campaign::ExecutorConfig executor_config;

  static ServeConfig from_json(const nlohmann::json& j, const std::string& where);
  static ServeConfig load(const std::filesystem::path& path) { return from_json(read_json_file(path), path.string()); }
  // Throws unless the settings are consistent (token for a non-loopback address, ranges).
  void validate(const std::string& where) const;
  nlohmann::json to_json() const;
  // What the Slurm executor works with.
  campaign::SlurmExecutorConfig slurm_executor() const {
    return {executor_config, database, result_dir, worker_stale_after_s};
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

// The worker's and the study's keys (no room of theirs reads them yet).
inline void read_worker(const JsonObject& o, fieldlog::ServeConfig& c) {
  c.queue_simulations = o.boolean_or("queue_simulations", c.queue_simulations);
  c.sim_preset = o.string_or("sim_preset", c.sim_preset);
  c.run_worker = o.boolean_or("run_worker", c.run_worker);
  c.result_dir = o.string_or("result_dir", c.result_dir);
  c.bed_cache_dir = o.string_or("bed_cache_dir", c.bed_cache_dir);
  c.worker_threads = static_cast<int>(o.integer_in("worker_threads", c.worker_threads, 0, 1024));
  c.worker_stale_after_s = static_cast<int>(o.integer_in("worker_stale_after_s", c.worker_stale_after_s, 1, 86400));
  c.worker_upload_limit_mb = static_cast<int>(o.integer_in("worker_upload_limit_mb", c.worker_upload_limit_mb, 1, 65536));
  c.checkpoint_every_s = o.number_or("checkpoint_every_s", c.checkpoint_every_s);
  if (auto sc = o.optional_object("soil_calibration")) {
    sc->only({"mode", "calibrate_at_depth_mm", "replicas", "sim_replicas", "soil_test_spheres"});
    auto& k = c.soil_calibration;
    k.mode = sc->string_or("mode", k.mode);
    if (k.mode != "auto" && k.mode != "off") sc->fail("mode", "must be \"auto\" or \"off\"");
    k.calibrate_at_depth_mm = sc->number_or("calibrate_at_depth_mm", k.calibrate_at_depth_mm);
    if (!(k.calibrate_at_depth_mm >= 0 && k.calibrate_at_depth_mm <= 2000))
      sc->fail("calibrate_at_depth_mm", "must be 0 (the middle depth with runs) ..2000");
    k.replicas = static_cast<int>(sc->integer_in("replicas", k.replicas, 1, 16));
    k.sim_replicas = static_cast<int>(sc->integer_in("sim_replicas", k.sim_replicas, 1, 16));
    k.soil_test_spheres = static_cast<int>(sc->integer_in("soil_test_spheres", k.soil_test_spheres, 0, 200000));
    if (k.soil_test_spheres > 0 && k.soil_test_spheres < 50) sc->fail("soil_test_spheres", "must be 0 (none) or at least 50");
  }
}

inline void validate_worker(const fieldlog::ServeConfig& c, const std::string& where) {
  auto bad = [&](const char* key, const std::string& what) { throw Error(where + ": field '" + key + "': " + what); };
  if (c.result_dir.empty()) bad("result_dir", "must not be empty");
  if (c.worker_threads < 0 || c.worker_threads > 1024) bad("worker_threads", "must be 0 (every core) ..1024");
  if (c.worker_stale_after_s < 1 || c.worker_stale_after_s > 86400) bad("worker_stale_after_s", "must be 1..86400");
  if (!(c.checkpoint_every_s > 0 && c.checkpoint_every_s <= 86400)) bad("checkpoint_every_s", "must be in (0, 86400]");
}

inline void worker_to_json(const fieldlog::ServeConfig& c, nlohmann::json& out) {
  out["queue_simulations"] = c.queue_simulations;
  out["sim_preset"] = c.sim_preset;
  out["run_worker"] = c.run_worker;
  out["result_dir"] = c.result_dir;
  out["bed_cache_dir"] = c.bed_cache_dir;
  out["worker_threads"] = c.worker_threads;
  out["worker_stale_after_s"] = c.worker_stale_after_s;
  out["worker_upload_limit_mb"] = c.worker_upload_limit_mb;
  out["checkpoint_every_s"] = c.checkpoint_every_s;
  const auto& k = c.soil_calibration;
  out["soil_calibration"] = {{"mode", k.mode}, {"calibrate_at_depth_mm", k.calibrate_at_depth_mm}, {"replicas", k.replicas},
                             {"sim_replicas", k.sim_replicas}, {"soil_test_spheres", k.soil_test_spheres}};
}

}  // namespace serve_config

inline ServeConfig ServeConfig::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only(serve_config::keys());
  ServeConfig c;
  c.http = web::HttpServerConfig::from_config(o);
  c.read(o);
  serve_config::read_worker(o, c);
  for (const auto name : outputs::output_names()) {
    if (!o.has(name)) continue;
    const std::string key(name);
    outputs::check_output(key, o.get(name), where);
    c.outputs[key] = o.get(name);
  }
  if (auto x = o.optional_object("executor")) c.executor_config = campaign::ExecutorConfig::from_json(*x);
  c.executor.type = c.executor_config.type;
  c.validate(where);
  return c;
}

inline void ServeConfig::validate(const std::string& where) const {
  http.validate(where);
  LoggerConfig::validate(where);
  serve_config::validate_worker(*this, where);
}

inline nlohmann::json ServeConfig::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  LoggerConfig::to_json(out);
  out["http"] = http.to_json();
  serve_config::worker_to_json(*this, out);
  for (const auto name : outputs::output_names()) {
    const auto it = outputs.find(std::string(name));
    out[std::string(name)] = it == outputs.end() ? nlohmann::json(nullptr) : it->second;
  }
  out["executor"] = executor_config.to_json();
  return out;
}

}  // namespace furrow::app
