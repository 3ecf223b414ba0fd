#pragma once
// The persistent simulation queue in the run store's SQLite file. A job is claimed inside a
// write transaction, so two workers never take the same one; the worker that holds it
// proves it on every heartbeat and on completion (the update names the worker), so a worker
// whose job was taken back after its heartbeat went stale cannot also finish it.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/store/sqlite.hpp"

namespace furrow::jobs {

// What a job does, stored by name in its parameters ("pass", "calibration", "soiltest"). pass:
// simulate the depth (its replicas); calibration: calibrate the cemented soil on `preset` against
// the field runs at the depth (docs/calibration.md); soil_test: a virtual laboratory test of
// `preset`'s soil, overrides {"test": "triaxial"|"shear", "spec": {...}} (docs/soil-tests.md),
// recorded under `soil_model` (or the preset's name). What runs each kind and what it queues
// when done: campaign/src/sim_runner.cpp's table.
enum class JobKind { pass, calibration, soil_test };
const char* job_kind_name(JobKind k);
std::optional<JobKind> job_kind_from_name(std::string_view name);

// Which kinds a worker claims: any, one, or all but one (the daemon's worker leaves the passes
// to Slurm).
struct KindFilter {
  std::optional<JobKind> only, except;
  KindFilter() = default;
  KindFilter(JobKind k) : only(k) {}  // NOLINT: one kind reads as the filter of that kind
  static KindFilter all_but(JobKind k) {
    KindFilter f;
    f.except = k;
    return f;
  }
};

// What a simulation job is: everything that decides its result, and nothing else, so that
// the hash identifies equal jobs.
struct SimParams {
  JobKind kind = JobKind::pass;
  double depth_setpoint_mm = 0;
  double speed_setpoint_mps = 0;
  std::string preset = "quick";
  std::string tool;                       // empty: the parametric subsoiler
  nlohmann::json overrides = nlohmann::json::object();
  int replicas = 1;                       // passes on independent beds (seed, seed + 1, ...)
  std::string soil_model;                 // the calibrated soil model `preset` is (empty: none)
  bool is_calibration() const { return kind == JobKind::calibration; }
  bool is_soil_test() const { return kind == JobKind::soil_test; }
  nlohmann::json to_json() const;
  static SimParams from_json(const nlohmann::json& j);
  std::string hash() const;               // SHA-like stable hex of the canonical JSON
};

// A job's life. Stored by name; queued, running and done are "live" (one per parameter set).
enum class JobState { queued, running, done, failed, cancelled };
const char* job_state_name(JobState s);
JobState job_state_from_name(std::string_view name);  // throws furrow::Error for another name
// Against a stored or documented name ("done"), as the JSON and the tests say it.
inline bool operator==(JobState s, std::string_view name) { return name == job_state_name(s); }
std::ostream& operator<<(std::ostream& os, JobState s);
// A job that has ended and can only be retried (failed, cancelled) or read (done).
inline bool finished(JobState s) { return s == JobState::done || s == JobState::failed || s == JobState::cancelled; }

struct Job {
  std::int64_t id = 0;
  SimParams params;
  std::string params_hash;
  JobState state = JobState::queued;
  double progress = 0;                    // 0..1
  std::string created_at, started_at, finished_at;
  int attempts = 0;
  int completions = 0;                    // times a worker ran it to the end (must stay <= 1)
  std::string worker;
  std::optional<double> heartbeat_unix_s;
  bool cancel_requested = false;
  std::string checkpoint_path, result_path, error;
  std::string executor_job;               // "slurm:1234" when a batch system runs it (schema v8)
  nlohmann::json summary;
  nlohmann::json to_json() const;
};

// The jobs table is schema version 3 of the run store (store/src/run_store.cpp, docs/store.md).
class JobQueue {
 public:
  explicit JobQueue(sql::Database& db, std::chrono::seconds stale_after = std::chrono::seconds(15));

  // Queues a job unless a queued, running or done job with the same hash exists; returns
  // the id of the new job, or of the existing one (and whether it was new).
  std::pair<std::int64_t, bool> enqueue(const SimParams& p);
  std::optional<Job> get(std::int64_t id);
  // The newest job with these parameters, any state (a sweep's grid point).
  std::optional<Job> newest_with(const SimParams& p);
  std::vector<Job> list();
  // The newest done (or else the newest) simulation job (not a calibration) for a depth and
  // speed, any preset.
  std::optional<Job> for_depth(double depth_setpoint_mm, std::optional<double> speed_mps = std::nullopt);

  // Takes the oldest queued job, or a running one whose heartbeat is older than stale_after;
  // only of the kinds `kinds` lets through (workers over HTTP take passes only), only job
  // `only_id` when it is not 0.
  std::optional<Job> claim(const std::string& worker, KindFilter kinds = {}, std::int64_t only_id = 0);
  // Records the batch system job that runs `id` (empty: none).
  void set_executor_job(std::int64_t id, const std::string& executor_job);
  // Ids of the pass jobs a claim could take now (queued, or running with a stale heartbeat), oldest first.
  std::vector<std::int64_t> claimable(KindFilter kinds = JobKind::pass);
  // Returns false if this worker no longer holds the job (taken back, or cancelled).
  bool heartbeat(std::int64_t id, const std::string& worker, double progress, const std::string& checkpoint_path = "");
  bool complete(std::int64_t id, const std::string& worker, const std::string& result_path, const nlohmann::json& summary);
  bool fail(std::int64_t id, const std::string& worker, const std::string& error);
  // A worker that is shutting down gives its running job back: queued again, progress and
  // checkpoint kept so that the next claim resumes it. False if this worker no longer holds
  // it or it has been cancelled meanwhile.
  bool release(std::int64_t id, const std::string& worker);

  // Cancel: a queued job at once; a running job is flagged and its worker stops at its next
  // heartbeat. Throws furrow::Error for an unknown id or a job already finished.
  Job cancel(std::int64_t id);
  // Retry: a failed or cancelled job goes back to queued (its error kept in history).
  Job retry(std::int64_t id);

 private:
  sql::Database& db_;
  std::chrono::seconds stale_after_;
};

}  // namespace furrow::jobs
