#pragma once
// The job runner that runs the subsoiler simulation (simlink/subsoiler.hpp) for a queued job,
// used by `furrow worker` and by the worker inside `furrow serve`.
//
// A job's parameters become a SimRequest: its preset (a bundled name or a JSON file), its
// tool (empty: the preset's; a .json file: a ToolSpec; anything else: an STL mesh put in the
// preset's tool), and its overrides, a JSON merge-patch (RFC 7396) onto the preset's JSON, so
// {"bed": {"seed": 7}} changes one setting. Every key of the overrides must be a setting of
// the preset: a misspelt key is an error, never silently ignored.
//
// Files: <result_dir>/job-<id>.h5 (the result; replicas 2, 3, ...: job-<id>-r2.h5, ...) and
// <result_dir>/job-<id>.ckpt.h5 (the checkpoint, removed once the job is done). A job whose
// previous attempt left a checkpoint resumes from it; if that checkpoint is missing or cannot be
// read, it starts afresh. Replicas already written by an earlier attempt are not run again.
//
// A calibration job (kind "calibration") runs the soil calibration (soil_calibration.hpp) on its
// preset at its depth; its trials so far are kept in <result_dir>/job-<id>.calibration.json, so
// a job taken back mid-way retraces them and runs only the rest. When it is done it queues the
// simulation of every depth with field runs with the calibrated model.
#include <filesystem>
#include <functional>
#include <string>

#include "furrow/jobs/job_files.hpp"
#include "furrow/jobs/worker.hpp"
#include "furrow/simlink/subsoiler.hpp"

namespace furrow::campaign {

struct SimRunnerOptions {
  std::filesystem::path result_dir = "results";  // made absolute when the runner is made
  std::filesystem::path bed_cache_dir;           // empty: simlink's default ($FURROW_BED_CACHE, ~/.cache/furrow/beds)
  int threads = 0;                               // 0: every core
  double checkpoint_every_s = 30;                // wall time between checkpoints
  // A pass job's replicas at once (ReplicaOptions::concurrent): 0 as the cores allow (two
  // side by side on two cores, a thread each), 1 one after another.
  int concurrent_replicas = 0;
  // Each progress report of the simulation (called from its stepping thread), for a log line.
  std::function<void(const jobs::Job&, double fraction, const std::string& stage)> on_progress;
  // Notes worth a line in the log (a checkpoint that could not be resumed from).
  std::function<void(const jobs::Job&, const std::string& note)> on_note;
  // Calibration jobs: the run store they read the field runs from and store the soil model in
  // (empty: calibration jobs fail, saying so), and the replicas of the simulations they queue
  // at every depth with runs once the model is made.
  std::filesystem::path db_path;
  int sim_replicas = 2;
  // Spheres of the triaxial test a calibration job queues of its model (0: none).
  int soil_test_spheres = 3000;
};

// The preset a job runs: its preset with its tool and overrides applied. Throws furrow::Error
// naming the job and the key for an unknown override or a bad value.
simlink::SimPreset job_preset(const jobs::Job& job);

// The request for a job, without its progress callback.
simlink::SimRequest make_sim_request(const jobs::Job& job, const SimRunnerOptions& opts);

jobs::JobRunner make_sim_runner(SimRunnerOptions opts);

}  // namespace furrow::campaign
