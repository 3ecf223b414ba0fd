#pragma once
// What a finished field run sets going, wherever it was logged (the daemon's runs, replay,
// CSV import): the simulation at its depth and speed, queued once per parameter set.
#include <string>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::app {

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

}  // namespace furrow::app
