#pragma once
// A worker runs jobs one at a time (the DEM uses every core). A heartbeat thread with its own
// database connection keeps the claim fresh and writes progress, so a long step inside the
// solver cannot make a live job look dead; when the heartbeat finds the job cancelled or
// taken back, it tells the runner to stop.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>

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
  bool stop_requested() const { return stop_.load(); }
  const std::filesystem::path& result_dir() const { return result_dir_; }
  // The checkpoint a previous attempt left, to resume from (empty: start afresh).
  const std::string& resume_from() const { return resume_from_; }

 private:
  friend class Worker;
  std::atomic<double> progress_{0};
  std::atomic<bool> stop_{false};
  std::string checkpoint_;
  std::atomic<bool> checkpoint_new_{false};
  std::filesystem::path result_dir_;
  std::string resume_from_;
};

struct RunnerResult {
  std::string result_path;
  nlohmann::json summary;
};
using JobRunner = std::function<RunnerResult(const Job&, JobContext&)>;

struct WorkerOptions {
  std::chrono::milliseconds heartbeat_interval{1000};
  std::chrono::milliseconds poll_interval{500};
  std::chrono::seconds stale_after{15};
  std::filesystem::path result_dir = "results";
};

class Worker {
 public:
  Worker(std::filesystem::path db_path, std::string name, JobRunner runner, WorkerOptions opts = {});
  // Claims and runs one job; false when the queue had none.
  bool run_one();
  // Runs jobs until `stop` becomes true.
  void run(const std::atomic<bool>& stop);
  const std::string& name() const { return name_; }

 private:
  std::filesystem::path db_path_;
  std::string name_;
  JobRunner runner_;
  WorkerOptions opts_;
};

// A worker name unique on this machine: host:pid:counter.
std::string default_worker_name();

}  // namespace furrow::jobs
