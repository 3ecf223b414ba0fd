#pragma once
// Calibrating the cemented soil against the field runs in a run store (docs/calibration.md):
// the target from the complete runs at one depth set-point, a strength search whose every trial
// is a set of replica passes, and the calibrated soil model written as a preset JSON beside the
// database and as a row of the store's soil_models table. Used by `furrow calibrate` and by the
// daemon's calibration jobs.
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/simlink/calibration.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"

namespace furrow::campaign {

// The field's mean steady draft at a depth set-point (and speed): the complete runs there.
struct FieldTarget {
  double depth_mm = 0, speed_mps = 0;
  double mean_n = 0, sd_n = 0;
  std::vector<std::int64_t> run_ids;
};
// No complete run at the depth: an error naming the depths that have complete runs.
FieldTarget field_target(store::RunStore& st, double depth_mm, std::optional<double> speed_mps = std::nullopt);
// The depth set-points with complete runs, ascending.
std::vector<double> depths_with_runs(store::RunStore& st);
// The middle one of those (the lower middle of an even count's two): where a calibration trains.
std::optional<double> middle_depth(const std::vector<double>& depths);

// Where a calibration's search starts (docs/calibration.md, "The method"): from the store's
// nearest model of the same base (its base preset's name and bed: the same particles and
// contact law; the same soil law; converged), nearest in training depth, then the newest. Its
// strength S_m gave its target T_m at its depth d_m; at depth d the simulated draft with S_m
// would be about T_m (d / d_m)^prior_depth_exponent, and the power law takes that to the new
// target T: S = S_m (T / (T_m (d / d_m)^q))^(1/prior_slope) (at the same depth, S_m (T /
// T_m)^(1/k)). Without one, the settings' first strength (3e5 Pa). Always within the range.
struct CalibrationStart {
  double strength_pa = 0;
  std::string model;  // the soil model it came from; empty: none
  std::string why;    // one line, for the log and the model's record
  nlohmann::json to_json() const;
  static CalibrationStart from_json(const nlohmann::json& j);
};
CalibrationStart calibration_start(const std::vector<store::SoilModel>& models, const simlink::SimPreset& base,
                                   double depth_mm, double target_n, const simlink::CalibrationSettings& settings,
                                   simlink::SoilLaw law = simlink::kDefaultSoilLaw);
// Where a law's search starts without a model to start from (Pa).
double default_first_strength(simlink::SoilLaw law, const simlink::CalibrationSettings& settings);

struct SoilCalibration {
  std::filesystem::path db;
  double depth_mm = 220;
  std::optional<double> speed_mps;
  std::string base_preset = simlink::default_base_preset(simlink::kDefaultSoilLaw);  // a name or a preset JSON file
  // Which soil is fitted: its one unknown is the contact cohesion (cohesive, the default) or the
  // bond strength (cemented); docs/calibration.md, "Soil laws".
  simlink::SoilLaw law = simlink::kDefaultSoilLaw;
  int replicas = 1;                   // passes per strength tried (run_replicas: the beds they use)
  simlink::CalibrationSettings settings;  // target_n is filled in from the field
  // Where the trial passes and the soil preset go (default: <db>.soils beside the database).
  std::filesystem::path out_dir;
  std::filesystem::path bed_cache_dir;
  int threads = 0;
  bool progress_bar = false;
  // Progress in [0, 1] of the whole search (its trial budget) and what is running.
  std::function<void(double, const std::string&)> progress;
  // Trials already done (a resumed calibration job) and a callback after each new one.
  std::vector<simlink::StrengthTrial> known;
  simlink::TrialDoneFn on_trial;
  // Where the search starts: given (--first-strength-pa, or a resumed job's saved start, so
  // that a model stored meanwhile does not move it and the known trials are retraced), else the
  // first known trial's strength, else calibration_start(). on_start hears it before any trial.
  std::optional<CalibrationStart> start;
  std::function<void(const CalibrationStart&)> on_start;
};

std::filesystem::path default_soil_dir(const std::filesystem::path& db);

// Runs the search and stores the model; returns it (with its id). Errors: no runs at the depth
// (naming the depths that have them), a target out of reach (simlink::UnreachableTarget).
store::SoilModel calibrate_soil(const SoilCalibration& c);

// The simulation replicas of one pass request: `replicas` passes, replica k on the bed of
// seed + k / 2, mirrored along the travel for odd k, written to out, out-r2, ..., and what they
// give together. Used by the calibration's trials and by simulation jobs alike.
struct ReplicaSet {
  std::vector<simlink::PassSummary> passes;  // each replica's summary, with its file
  double mean_n = 0, spread_n = 0;
  bool levels_off = true;  // every replica levels off
  // A simulation job's summary: the first replica's, plus (more than one) the replicas, their
  // mean, spread and levels_off (docs/api.md).
  simlink::PassJobSummary job_summary() const;
};
std::filesystem::path replica_file(const std::filesystem::path& out, int k);  // k = 0: out itself
simlink::SimRequest replica_request(const simlink::SimRequest& base, int k);

// How many replicas run at once and with how many OpenMP threads each (docs/calibration.md,
// "Replicas"): T = the request's threads (0: every core, omp_get_num_procs), C = min(replicas,
// T, the option's `concurrent` when > 0) passes at once, max(1, T / C) threads each. C = 1 is
// the passes one after another with the request's own threads.
struct ReplicaOptions {
  int concurrent = 0;  // 0: as the cores allow; 1: one after another; n: at most n at once
  // Replicas the runner will read back instead of running (an earlier attempt finished them):
  // their beds are not settled beforehand.
  std::function<bool(const simlink::SimRequest& replica, int k)> finished;
};
struct ReplicaPlan {
  int concurrent = 1;    // passes at once
  int threads_each = 0;  // each pass's SimRequest::threads (0: the request's, when one at a time)
};
ReplicaPlan replica_plan(int request_threads, int replicas, const ReplicaOptions& options = {});

// Thrown from a replica's progress callback once another replica has failed, so that the
// replicas beside it stop at their next report; a ReplicaRunner must let it through.
struct ReplicaAbandoned : std::runtime_error {
  ReplicaAbandoned() : std::runtime_error("replica abandoned: another replica of the pass failed") {}
};

// Runs replica k's request, giving its summary. The replica's request carries run_replicas'
// progress: the runner calls it with the replica's own fraction (it reports the replicas'
// combined fraction to the base request's progress, from one thread at a time, and throws
// ReplicaAbandoned once another replica has failed). The default runs the pass.
using ReplicaRunner = std::function<simlink::PassSummary(const simlink::SimRequest& replica, int k)>;
// Side by side (each concurrent pass in a thread of its own, the beds they need settled first,
// once each) when the plan says so, else one after another: the same files and summaries
// either way, bit for bit. The first replica's error is rethrown once every thread has stopped.
ReplicaSet run_replicas(const simlink::SimRequest& base, int replicas, const ReplicaRunner& run_one = {},
                        const ReplicaOptions& options = {});

}  // namespace furrow::campaign
