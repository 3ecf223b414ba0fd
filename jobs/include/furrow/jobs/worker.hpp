#pragma once
// A worker runs jobs one at a time (the DEM uses every core). A heartbeat thread with its own
// database connection keeps the claim fresh and writes progress, so a long step inside the
// solver cannot make a live job look dead; when the heartbeat finds the job cancelled or
// taken back, it tells the runner to stop. A worker told to shut down (SIGINT, SIGTERM) stops
// its runner the same way and puts the job back in the queue, its checkpoint kept, so the
// next worker resumes it at once instead of waiting for the heartbeat to go stale.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <mutex>
#include <string>
#include <vector>

#include "furrow/jobs/job_queue.hpp"

namespace furrow::jobs {

// Thrown out of a runner when it has been told to stop.
class JobStopped : public std::runtime_error {
 public:
  JobStopped() : std::runtime_error("job stopped") {}
};

class JobContext {
 public:
  // Called by the runner as it goes: fraction done in [0, 1] and, when it has written one,
  // the path of its latest checkpoint. Throws JobStopped once the job is cancelled or lost.
  void report(double fraction, const std::string& checkpoint_path = "");
  bool stop_requested() const { return stop_.load() || shutting_down(); }
  double fraction() const { return progress_.load(); }  // the last fraction reported
  const std::filesystem::path& result_dir() const { return result_dir_; }
  // The checkpoint a previous attempt left, to resume from (empty: start afresh).
  const std::string& resume_from() const { return resume_from_; }

 private:
  friend class Worker;
  bool shutting_down() const { return shutdown_ != nullptr && shutdown_->load(); }
  std::atomic<double> progress_{0};
  std::atomic<bool> stop_{false};
  // The runner writes checkpoint paths, the heartbeat thread takes them. A job whose replicas
  // run side by side (campaign::run_replicas) writes one checkpoint per replica, often within
  // the same beat: each path waits for the heartbeat, none is replaced by another's.
  std::vector<std::string> take_checkpoints();
  void give_back_checkpoints(const std::vector<std::string>& paths);  // a beat that failed
  std::mutex checkpoint_m_;
  std::vector<std::string> checkpoints_;  // guarded by checkpoint_m_; distinct, empty once taken
  std::filesystem::path result_dir_;
  std::string resume_from_;
  const std::atomic<bool>* shutdown_ = nullptr;  // the worker's stop flag, if it has one
};

struct RunnerResult {
  std::string result_path;
  nlohmann::json summary;
};
using JobRunner = std::function<RunnerResult(const Job&, JobContext&)>;

// What happened to each job, for the worker's log. `finished` gets the outcome: done,
// failed (detail: the error), cancelled, released (the worker was stopped; the job is queued
// again) or lost (another worker took it back after this one's heartbeat went stale).
struct WorkerEvents {
  std::function<void(const Job&)> started;
  std::function<void(const Job&, const std::string& outcome, const std::string& detail)> finished;
};

// Where a worker's jobs come from and where it reports: the SQLite queue on this machine
// (SqliteJobSource), or the daemon over HTTP (web/job_client.hpp). A claimed job's `worker` is
// its fencing token: every later call names the job by it, and fails once the job is no
// longer held by it (taken back, cancelled). The worker makes two sources, one for its own
// thread and one for the heartbeat's.
class JobSource {
 public:
  virtual ~JobSource() = default;
  // Claims the next job; its files (a checkpoint to resume from) are in place when it returns.
  virtual std::optional<Job> claim() = 0;
  // False when the job is no longer held (taken back or cancelled); throws furrow::Error when
  // the queue cannot be reached (the next beat tries again).
  virtual bool heartbeat(const Job& job, double progress, const std::string& checkpoint_path) = 0;
  virtual bool complete(const Job& job, const RunnerResult& result) = 0;
  virtual bool fail(const Job& job, const std::string& error) = 0;
  virtual bool release(const Job& job) = 0;
  virtual std::optional<JobState> state(const Job& job) = 0;  // for the log: cancelled, or lost
  virtual std::string where() const = 0;                      // the database or the URL
};
using JobSourceFactory = std::function<std::unique_ptr<JobSource>()>;

// The SQLite queue: a connection of its own per source.
class SqliteJobSource final : public JobSource {
 public:
  SqliteJobSource(const std::filesystem::path& db_path, std::string worker, std::chrono::seconds stale_after,
                  KindFilter kinds = {}, std::int64_t only_id = 0);
  std::optional<Job> claim() override;
  bool heartbeat(const Job& job, double progress, const std::string& checkpoint_path) override;
  bool complete(const Job& job, const RunnerResult& result) override;
  bool fail(const Job& job, const std::string& error) override;
  bool release(const Job& job) override;
  std::optional<JobState> state(const Job& job) override;
  std::string where() const override { return path_; }

 private:
  std::string path_, worker_;
  KindFilter kinds_;
  std::int64_t only_id_ = 0;
  sql::Database db_;
  JobQueue queue_;
};

struct WorkerOptions {
  std::chrono::milliseconds heartbeat_interval{1000};
  std::chrono::milliseconds poll_interval{500};
  std::chrono::seconds stale_after{15};
  std::filesystem::path result_dir = "results";  // created if missing; JobContext::result_dir()
  KindFilter kinds;                               // claim only jobs of these kinds
  std::int64_t only_job = 0;                      // claim only this job (furrow worker --job)
  WorkerEvents events;
};

class Worker {
 public:
  Worker(std::filesystem::path db_path, std::string name, JobRunner runner, WorkerOptions opts = {});
  Worker(JobSourceFactory source, std::string name, JobRunner runner, WorkerOptions opts = {});
  // Claims and runs one job; false when the queue had none. When `shutdown` becomes true the
  // runner is stopped at its next report and the job goes back to the queue.
  bool run_one(const std::atomic<bool>* shutdown = nullptr);
  // Runs jobs until `stop` becomes true (the running job is stopped and queued again).
  // With `until_empty`, returns as soon as there is nothing to claim.
  void run(const std::atomic<bool>& stop, bool until_empty = false);
  const std::string& name() const { return name_; }

 private:
  JobSourceFactory source_;
  std::string name_;
  JobRunner runner_;
  WorkerOptions opts_;
};

// A worker name unique on this machine: host:pid:counter.
std::string default_worker_name();

}  // namespace furrow::jobs
