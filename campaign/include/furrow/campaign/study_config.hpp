#pragma once
// The daemon's settings for the simulation worker and the study: campaign's keys of `furrow
// serve`'s config file (docs/config.md), which app/ composes with the other rooms'
// (app/config_files.hpp).
#include <string>

#include <nlohmann/json.hpp>

#include "furrow/campaign/slurm_executor.hpp"
#include "furrow/common/json_file.hpp"

namespace furrow::campaign {

struct StudyConfig {
  bool queue_simulations = true;       // a finished run queues the simulation at its depth
  // The preset the daemon simulates on; empty: the soil law's calibration preset
  // (simlink::default_base_preset: quick-long for the cohesive soil) when calibrating, `quick`
  // (as printed) when not. preset() says which.
  std::string sim_preset;
  std::string preset() const;
  // The simulation worker inside the daemon (the same loop as `furrow worker`).
  bool run_worker = true;
  std::string result_dir = "results";  // <result_dir>/job-<id>.h5
  std::string bed_cache_dir;           // empty: simlink's default ($FURROW_BED_CACHE, ~/.cache/furrow/beds)
  int worker_threads = 0;              // 0: every core
  int worker_stale_after_s = 15;       // a running job without a heartbeat this long is taken back
  int worker_upload_limit_mb = 1024;   // largest checkpoint or result a worker over HTTP may upload
  double checkpoint_every_s = 30;      // wall time between a running job's checkpoints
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
    // The soil law the automatic calibration fits ("cohesive", the default, or "cemented";
    // simlink/calibration.hpp SoilLaw).
    std::string soil_law = "cohesive";
    bool automatic() const { return mode == "auto"; }
  } soil_calibration;
  // Which executor runs the pass jobs, "local" or "slurm", and the Slurm executor's settings
  // (the file's "executor", slurm_executor.hpp).
  ExecutorConfig executor;

  // The worker's and the study's keys of `daemon` (the config file's object; its other keys are
  // the other rooms'), over what is set; throws furrow::Error naming the file and the field.
  void read(const JsonObject& daemon);
  // Throws unless the settings are in range (after the command line's flags are applied).
  void validate(const std::string& where) const;
  // Adds the worker's and the study's keys to `out`.
  void to_json(nlohmann::json& out) const;
};

}  // namespace furrow::campaign
