#pragma once
// What a finished field run sets going, wherever it was logged (the daemon's runs, replay,
// CSV import): the simulation at its depth and speed, queued once per parameter set.
#include <string>

#include "furrow/fieldlog/config.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/campaign/soil_calibration.hpp"

namespace furrow::campaign {

// Queues the simulation for `run` with `preset` (the queue keeps one live job per parameter
// set, so six runs at three depths give three jobs). A run with no samples queues nothing.
// Returns the job's id, or 0 when nothing was queued.
inline std::int64_t queue_simulation_for(store::RunStore& st, const store::RunRow& run, const std::string& preset) {
  if (run.summary.sample_count == 0) return 0;
  jobs::JobQueue q(st.db());
  jobs::SimParams p;
  p.depth_setpoint_mm = run.info.depth_setpoint_mm;
  p.speed_setpoint_mps = run.info.speed_setpoint_mps;
  p.preset = preset;
  return q.enqueue(p).first;
}

// With the soil calibration on "auto" (docs/calibration.md): a finished run queues the
// simulation at its depth with the newest soil model calibrated on `preset`; without one, the
// calibration job once two depths have complete runs (the model's own simulations of every
// depth follow it). Returns the job's id, or 0 when nothing was queued.
inline std::int64_t queue_calibrated_work_for(store::RunStore& st, const store::RunRow& run, const std::string& preset,
                                              const fieldlog::ServeConfig::SoilCalibrationConfig& cal) {
  if (run.summary.sample_count == 0) return 0;
  jobs::JobQueue q(st.db());
  store::SoilModels models(st.db());
  const std::string base = simlink::SimPreset::load(preset).name;
  jobs::SimParams p;
  p.speed_setpoint_mps = run.info.speed_setpoint_mps;
  if (auto m = models.newest_for(base)) {
    p.depth_setpoint_mm = run.info.depth_setpoint_mm;
    p.preset = m->preset_path;
    p.soil_model = m->name;
    p.replicas = cal.sim_replicas;
    return q.enqueue(p).first;
  }
  const auto depths = depths_with_runs(st);
  if (depths.size() < 2) return 0;
  const double at = cal.calibrate_at_depth_mm > 0 ? cal.calibrate_at_depth_mm : *middle_depth(depths);
  bool has_runs = false;
  for (double d : depths) has_runs = has_runs || std::abs(d - at) <= 0.5;
  if (!has_runs) return 0;  // the training depth has no complete run yet
  p.kind = "calibration";
  p.depth_setpoint_mm = at;
  p.preset = preset;
  p.replicas = cal.replicas;
  return q.enqueue(p).first;
}

}  // namespace furrow::campaign
