#pragma once
// The simulated side at one depth: the newest done pass job there (else the newest job), its
// figures from the result file, or from the job's summary when the file cannot be read.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/store/soil_models.hpp"

namespace furrow::comparison {

// A job of several replicas (passes on other arrangements of the bed) is judged by the
// replicas' mean: the field is compared with that, not with whichever bed came first.
struct SimAtDepth {
  struct Replica {
    double mean_n = 0;
    bool levels_off = false;
    std::string file;  // its result file (the first replica's is the job's result_path)
  };
  std::optional<jobs::Job> job;
  std::optional<simlink::PassResult> result;  // the first replica's file
  std::string error;                          // why the result file was not read
  // mean: the replicas' mean when the job ran several; p2p and steady_start: the first
  // replica's (the curve drawn).
  std::optional<double> mean, p2p, steady_start;
  std::optional<bool> levels_off;              // every replica's; null until the job is done
  std::optional<double> trend_n, trend_share;  // the first replica's
  std::vector<Replica> replicas;               // from the job's summary; empty for a job of one pass
  std::optional<double> spread_n;              // the replicas' sample standard deviation (none for one pass)
  std::string soil_model;                      // the calibrated soil model the job ran; empty: a printed preset
  bool rising() const { return levels_off && !*levels_off; }
  // Passes the job ran (or, not done yet, will run).
  int replica_count() const {
    if (!replicas.empty()) return static_cast<int>(replicas.size());
    if (job && job->state != jobs::JobState::done) return std::max(1, job->params.replicas);
    return 1;
  }
};
// With `curve`, the result's series are read too.
SimAtDepth sim_at(jobs::JobQueue& q, double depth_mm, bool curve);
// The same for a job already found (a pass job, of any state).
SimAtDepth sim_of(jobs::Job job, bool curve);

// What a depth's simulated value is to the calibrated soil: the depth its strength was fitted
// at (agreement there is by construction), a depth it was not fitted to (a prediction), or no
// calibrated soil at all (Table 1 as printed). `none`: no job, or its model is not in the store.
enum class SimRole { none, as_printed, training, held_out };
// "as printed", "training", "held-out"; "" for none.
const char* sim_role_name(SimRole r);
// The role of a depth's simulation to `model`, the soil model the job ran (null when it ran
// none, or it is not in the store).
SimRole sim_role(const SimAtDepth& s, double depth_mm, const store::SoilModel* model);
// The model of that name in `models`, or null (also for an empty name).
const store::SoilModel* find_model(const std::vector<store::SoilModel>& models, const std::string& name);

}  // namespace furrow::comparison
