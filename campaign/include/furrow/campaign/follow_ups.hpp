#pragma once
// What follows what in the study: what a finished field run queues (wherever it was logged: the
// daemon's runs, replay, CSV import), and what a finished job queues. The job kinds' table in
// campaign/src/sim_runner.cpp names these as each kind's follow-ups.
#include <cstdint>
#include <string>

#include "furrow/campaign/study_config.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"

namespace furrow::campaign {

// Queues the simulation for `run` with `preset` (the queue keeps one live job per parameter
// set, so six runs at three depths give three jobs). A run with no samples queues nothing.
// Returns the job's id, or 0 when nothing was queued.
// `is_new` (if given) says whether the job is new or was in the queue already.
std::int64_t queue_simulation_for(store::RunStore& st, const store::RunRow& run, const std::string& preset,
                                  bool* is_new = nullptr);

// With the soil calibration on "auto" (docs/calibration.md): a finished run queues the
// simulation at its depth with the newest soil model calibrated on `preset`; without one, the
// calibration job once two depths have complete runs (the model's own simulations of every
// depth follow it). Returns the job's id, or 0 when nothing was queued.
std::int64_t queue_calibrated_work_for(store::RunStore& st, const store::RunRow& run, const std::string& preset,
                                       const StudyConfig::SoilCalibrationConfig& cal);

// A calibrated model's own work: its simulation at every depth with field runs (the training
// depth too: its replicas are the report's, beside the held-out depths'), `sim_replicas` each,
// then (soil_test_spheres > 0) its triaxial test for the soil page and the tine theory.
void queue_model_work(store::RunStore& st, const store::SoilModel& m, int sim_replicas, int soil_test_spheres);

}  // namespace furrow::campaign
