#pragma once
// `furrow serve`'s configuration (docs/config.md). Unknown keys are errors naming the key.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"
#include "furrow/daq/source.hpp"
#include "furrow/outputs/influx_sink.hpp"

namespace furrow::fieldlog {

struct ServeConfig {
  std::string source;                  // a source URI; empty: no source (API and report only)
  std::string database = "furrow.db";
  std::string journal_dir = "journal";
  std::string http_address = "127.0.0.1";
  int http_port = 8080;
  std::optional<std::string> token;    // required when http_address is not loopback
  // Connections the HTTP server holds at once, and of them event streams (/api/live); 0: from
  // the process's file limit (RLIMIT_NOFILE), leaving room for the database, journal and worker.
  int http_max_connections = 0;
  int http_max_event_streams = 0;
  std::string layout, calibration, geometry;  // files; empty: built in
  double default_depth_mm = 220;       // geometry used for the live view between runs
  int commit_interval_ms = 500;        // samples reach SQLite at least this often
  int journal_flush_interval_ms = 1000;
  double live_max_rate_hz = 50;
  double gap_threshold_s = 1.0;        // silence longer than this inside a run is a gap
  daq::ReconnectPolicy reconnect;
  bool queue_simulations = true;       // a finished run queues the simulation at its depth
  std::string sim_preset = "quick";
  // The simulation worker inside the daemon (the same loop as `furrow worker`).
  bool run_worker = true;
  std::string result_dir = "results";  // <result_dir>/job-<id>.h5
  std::string bed_cache_dir;           // empty: simlink's default ($FURROW_BED_CACHE, ~/.cache/furrow/beds)
  int worker_threads = 0;              // 0: every core
  int worker_stale_after_s = 15;       // a running job without a heartbeat this long is taken back
  int worker_upload_limit_mb = 1024;   // largest checkpoint or result a worker over HTTP may upload
  double checkpoint_every_s = 30;      // wall time between a running job's checkpoints
  bool integrity_check = false;        // at start, PRAGMA integrity_check instead of quick_check
  // The soil calibration (docs/calibration.md). "auto": once complete runs exist at two or more
  // depths and no model is calibrated on sim_preset, a calibration job is queued at
  // calibrate_at_depth_mm (0: the middle depth with runs), and every depth is then simulated
  // with the model (sim_replicas passes each); runs at one depth only queue nothing yet.
  // "off": each finished run queues sim_preset's simulation at its depth, as printed.
  struct SoilCalibrationConfig {
    std::string mode = "auto";
    double calibrate_at_depth_mm = 0;
    int replicas = 1;       // passes per strength tried
    int sim_replicas = 2;   // passes per depth simulated with the model
    // Once the model is made, a triaxial test of it (25, 50, 100 kPa) on a specimen of this
    // many spheres is queued after the depths' simulations, for the report's soil page and its
    // tine-theory line (docs/soil-tests.md); 0: none.
    int soil_test_spheres = 3000;
    bool automatic() const { return mode == "auto"; }
  } soil_calibration;
  // Committed samples published to an MQTT broker (outputs/mqtt_sink.hpp, docs/config.md);
  // no host: none. The sink has its own bounded queue: a slow or absent broker never holds up
  // logging, and what it cannot take is counted as dropped in /api/status.
  struct MqttOutputConfig {
    std::string host;
    int port = 1883;
    std::string topic = "furrow";  // messages go to <topic>/runs/<run id>/samples
    int queue_limit = 1000;        // batches (one per commit, 0.5 s by default) held while the broker is away
    std::string client_id = "furrow";
    bool enabled() const { return !host.empty(); }
  } mqtt;
  // Committed samples, run events and decode counters to InfluxDB in line protocol
  // (outputs/influx_sink.hpp, docs/config.md); no url: none. The token is read from
  // token_file, else the environment's FURROW_INFLUX_TOKEN, when the daemon starts.
  struct InfluxOutputConfig {
    std::string url;               // http://HOST:PORT
    std::string api = "v2";        // "v2": org + bucket; "v1": db
    std::string org, bucket, db;
    std::string token_file;
    int queue_limit = 100000;      // lines held while the server is away (about 15 min at 100 Hz)
    int batch_lines = 5000;
    bool enabled() const { return !url.empty(); }
    // Reads the token; throws furrow::Error naming the token file when it cannot.
    outputs::InfluxSinkConfig sink_config() const;
  } influxdb;

  // Who runs the queued pass jobs (docs/config.md, "executor"): "local", the daemon's own
  // worker (run_worker) and any `furrow worker`; or "slurm", one `sbatch` job per queued pass job
  // running `furrow worker --url ... --once --job ID`, at most max_jobs at a time, tracked with
  // squeue and cancelled with scancel. With slurm the daemon's own worker takes only the other
  // kinds (calibrations, soil tests: they need the database).
  struct ExecutorConfig {
    std::string type = "local";
    int max_jobs = 4;
    std::vector<std::string> sbatch_args;   // e.g. ["--partition=dem", "--time=02:00:00", "--cpus-per-task=8"]
    std::string furrow_path = "furrow";     // the furrow the compute nodes run
    std::string url;                        // where the nodes reach this daemon; empty: its own address
    std::string token_file;                 // the API token file the nodes read (a shared path)
    std::vector<std::string> worker_args;   // more `furrow worker` arguments (--threads, --bed-cache)
    double poll_interval_s = 2;
    bool slurm() const { return type == "slurm"; }
  } executor;

  static ServeConfig from_json(const nlohmann::json& j, const std::string& where);
  static ServeConfig load(const std::filesystem::path& path);
  nlohmann::json to_json() const;
  // Throws unless the settings are consistent (token for a non-loopback address, ranges).
  void validate(const std::string& where) const;
};

bool is_loopback_address(const std::string& address);
// An address the HTTP server can bind: IPv4 or IPv6 text, or "localhost".
bool is_ip_address(const std::string& address);

}  // namespace furrow::fieldlog
