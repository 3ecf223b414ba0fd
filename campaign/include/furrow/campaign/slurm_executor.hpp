#pragma once
// The daemon's Slurm executor (docs/config.md, "executor"): each claimable pass job (queued, or
// running with a stale heartbeat) gets one `sbatch` job that runs
// `furrow worker --url DAEMON --once --job ID` on a compute node, at most max_jobs at a time.
// A loop of its own polls `squeue`: a Slurm job that is gone (done, node failure, scancel, time
// limit) frees its slot, and a furrow job it left running is taken back by the heartbeat rule
// and submitted again; a furrow job cancelled through the API has its Slurm job scancel'ed.
// The Slurm job id is the job's `executor_job` (`slurm:ID`, schema v8): sbatch's standard output
// alone, which must be `ID` or `ID;CLUSTER`; its standard error goes to the daemon's log. A
// failed sbatch is tried again after 1 s, doubling to 5 min; one that succeeds with an answer
// that is no id fails its furrow job (it may have queued a Slurm job we cannot follow).
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/jobs/job_queue.hpp"

namespace furrow::campaign {

// The daemon's "executor" section (docs/config.md, "Who runs the simulations"): "local", the
// daemon's own worker (run_worker) and any `furrow worker`; or "slurm", one `sbatch` job per
// queued pass job running `furrow worker --url ... --once --job ID`, at most max_jobs at a
// time, tracked with squeue and cancelled with scancel. With slurm the daemon's own worker
// takes only the other kinds (calibrations, soil tests: they need the database).
struct ExecutorConfig {
  std::string type = "local";
  int max_jobs = 4;
  std::vector<std::string> sbatch_args;   // e.g. ["--partition=dem", "--time=02:00:00", "--cpus-per-task=8"]
  std::string furrow_path = "furrow";     // the furrow the compute nodes run
  std::string url;                        // where the nodes reach this daemon; empty: its own address
  std::string token_file;                 // the API token file the nodes read (a shared path)
  std::vector<std::string> worker_args;   // more `furrow worker` arguments (--threads, --bed-cache)
  double poll_interval_s = 2;
  bool slurm() const { return type == "slurm"; }
  // Throws furrow::Error naming the section and the field.
  static ExecutorConfig from_json(const JsonObject& section);
  nlohmann::json to_json() const;
};

// What the Slurm executor works with: its section, and the daemon's queue and folders.
struct SlurmExecutorConfig {
  ExecutorConfig executor;
  std::string database;                // the job queue's file
  std::string result_dir = "results";  // sbatch's output files go to RESULT_DIR/slurm
  int worker_stale_after_s = 15;       // a running job without a heartbeat this long is claimable
};

class SlurmExecutor {
 public:
  // `daemon_url`: the daemon's own address, used when the config names no url.
  SlurmExecutor(SlurmExecutorConfig cfg, std::string daemon_url);
  ~SlurmExecutor();
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;
  nlohmann::json status() const;

  // One round: look at Slurm, cancel, submit (public for tests and for the loop).
  void poll_once();
  // The `sbatch` command line for one job (shell words, quoted), as submitted.
  std::string sbatch_command(std::int64_t job_id) const;

 private:
  void loop();
  // squeue's view of our jobs: Slurm id -> state (PENDING, RUNNING, ...).
  // Throws furrow::Error when squeue fails (the loop records it as last_error).
  std::map<std::string, std::string> slurm_jobs() const;
  // sbatch for job `id`; true when submitted (its id recorded), else `error` says why, and the
  // job is failed (an answer that is no job id) or sbatch backs off (a failed sbatch).
  bool submit(jobs::JobQueue& q, std::int64_t id, std::string& error);

  SlurmExecutorConfig cfg_;
  std::string url_;
  std::filesystem::path log_dir_;
  mutable std::mutex mutex_;
  std::uint64_t submitted_ = 0, cancelled_ = 0, submit_errors_ = 0;
  // After a failed sbatch no other is run before this (the loop's own).
  std::chrono::steady_clock::time_point sbatch_retry_at_{};
  double sbatch_backoff_s_ = 0;
  std::string sbatch_error_;
  std::map<std::string, std::string> alive_;  // last poll's, for the status
  std::set<std::string> scancelled_;          // Slurm jobs already told to go (the loop's own)
  std::string last_error_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A shell command line's standard output and standard error (apart), and its exit status
// (-1 when it could not be run or did not exit).
struct ShellResult {
  std::string out, err;
  int status = -1;
};
ShellResult run_shell(const std::string& command);
// The Slurm job id in `sbatch --parsable`'s standard output ("ID" or "ID;CLUSTER", one line),
// or nullopt for anything else.
std::optional<std::string> parsable_job_id(const std::string& stdout_text);
// One word for sh: 'like this', with any ' inside made safe.
std::string shell_quoted(const std::string& word);

}  // namespace furrow::campaign
