#pragma once
// A jobs::Worker running the subsoiler simulation, with its log lines: one when a job starts,
// one when it ends (done, failed, cancelled, released, lost), and a progress line every few
// seconds or when the stage changes. Shared by `furrow worker` and `furrow serve`.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include "furrow/campaign/study_config.hpp"
#include "furrow/jobs/worker.hpp"
#include "furrow/campaign/sim_runner.hpp"

namespace furrow::campaign {

struct SimWorkerSetup {
  std::filesystem::path db;
  // A daemon's URL: the jobs come over HTTP (web/job_client.hpp) instead of from `db`.
  std::string url;
  std::optional<std::string> token;
  jobs::KindFilter kinds;  // claim only these jobs (jobs::WorkerOptions)
  std::int64_t only_job = 0;
  std::string name;                    // empty: jobs::default_worker_name()
  SimRunnerOptions runner;             // its on_progress and on_note are set here
  std::chrono::seconds stale_after{15};
  std::FILE* log = stdout;
  std::string prefix;                  // put before every log line
  double progress_every_s = 5;
};

jobs::Worker make_sim_worker(SimWorkerSetup setup);

// `furrow serve`'s worker: the config's database, result and bed cache dirs, threads, stale
// limit and checkpoint interval; log lines on stderr.
SimWorkerSetup serve_worker_setup(const StudyConfig& cfg, const std::string& database);

// A worker on its own thread, at a lower CPU priority (nice +10, inherited by the DEM's
// OpenMP threads) so that the daemon's logging and HTTP threads keep theirs. stop() (and the
// destructor) stops the running job at its next progress report, puts it back in the queue
// and joins.
class BackgroundWorker {
 public:
  explicit BackgroundWorker(SimWorkerSetup setup, int nice = 10);
  ~BackgroundWorker() { stop(); }
  BackgroundWorker(const BackgroundWorker&) = delete;
  BackgroundWorker& operator=(const BackgroundWorker&) = delete;
  void stop();

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace furrow::campaign
