#include "furrow/jobs/worker.hpp"

#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>
#include <utility>

#include "furrow/common/error.hpp"

namespace furrow::jobs {

std::string JobContext::take_checkpoint() {
  std::lock_guard lk(checkpoint_m_);
  return std::exchange(checkpoint_, std::string());
}

void JobContext::report(double fraction, const std::string& checkpoint_path) {
  progress_ = std::min(1.0, std::max(0.0, fraction));
  if (!checkpoint_path.empty()) {
    std::lock_guard lk(checkpoint_m_);
    checkpoint_ = checkpoint_path;
  }
  if (stop_ || shutting_down()) throw JobStopped();
}

std::string default_worker_name() {
  static std::atomic<int> n{0};
  char host[128] = "host";
  gethostname(host, sizeof host - 1);
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + std::to_string(++n);
}

Worker::Worker(std::filesystem::path db_path, std::string name, JobRunner runner, WorkerOptions opts)
    : db_path_(std::move(db_path)), name_(std::move(name)), runner_(std::move(runner)), opts_(std::move(opts)) {}

bool Worker::run_one(const std::atomic<bool>* shutdown) {
  sql::Database db(db_path_);
  JobQueue q(db, opts_.stale_after);
  const auto job = q.claim(name_);
  if (!job) return false;
  if (opts_.events.started) opts_.events.started(*job);

  JobContext ctx;
  ctx.result_dir_ = opts_.result_dir;
  ctx.resume_from_ = job->checkpoint_path;
  ctx.progress_ = job->progress;
  ctx.shutdown_ = shutdown;

  // Heartbeat on its own connection and thread: the runner may sit in one long solver step.
  std::mutex m;
  std::condition_variable cv;
  bool finished = false;
  std::string beat_error;  // the heartbeat could not run at all (guarded by m)
  std::thread beat([&] {
    try {
      sql::Database hdb(db_path_);
      JobQueue hq(hdb, opts_.stale_after);
      std::unique_lock lk(m);
      while (!cv.wait_for(lk, opts_.heartbeat_interval, [&] { return finished; })) {
        const std::string cp = ctx.take_checkpoint();
        try {
          if (!hq.heartbeat(job->id, name_, ctx.progress_.load(), cp)) ctx.stop_ = true;
        } catch (const Error&) {
          // A busy database is not a lost job; the next beat tries again.
          if (!cp.empty()) {
            std::lock_guard cl(ctx.checkpoint_m_);
            if (ctx.checkpoint_.empty()) ctx.checkpoint_ = cp;  // unless a newer one came meanwhile
          }
        }
      }
    } catch (const std::exception& e) {
      // Without a heartbeat the job would be taken back under the runner: stop it, and give
      // it back below.
      std::lock_guard lk(m);
      beat_error = std::string("heartbeat: ") + e.what();
      ctx.stop_ = true;
    }
  });
  auto stop_beat = [&] {
    if (!beat.joinable()) return;
    {
      std::lock_guard lk(m);
      finished = true;
    }
    cv.notify_all();
    beat.join();
  };
  struct JoinAtExit {
    const decltype(stop_beat)& f;
    ~JoinAtExit() { f(); }
  } join_at_exit{stop_beat};
  // Why a job this worker stopped holding ended: cancelled by a user, or taken back.
  auto gone = [&] {
    const auto now = q.get(job->id);
    return now && now->state == JobState::cancelled ? std::string("cancelled") : std::string("lost");
  };

  std::string outcome, detail;
  try {
    // The directory may fail to appear (permissions, full disk): a failed job, not a dead worker.
    std::filesystem::create_directories(ctx.result_dir_);
    const RunnerResult r = runner_(*job, ctx);
    stop_beat();
    if (!ctx.stop_ && q.complete(job->id, name_, r.result_path, r.summary)) {
      outcome = "done";
      detail = r.result_path;
    } else {
      q.fail(job->id, name_, "stopped");  // cancelled (or no longer ours: then this changes nothing)
      outcome = gone();
    }
  } catch (const JobStopped&) {
    stop_beat();
    if ((!ctx.stop_ && ctx.shutting_down()) || !beat_error.empty()) {
      detail = beat_error;
      if (q.release(job->id, name_)) {
        outcome = "released";
      } else {
        q.fail(job->id, name_, "cancelled");  // cancelled meanwhile (or no longer ours: no change)
        outcome = gone();
      }
    } else {
      q.fail(job->id, name_, "cancelled");
      outcome = gone();
    }
  } catch (const std::exception& e) {
    stop_beat();
    detail = e.what();
    outcome = q.fail(job->id, name_, e.what()) ? job_state_name(q.get(job->id)->state) : gone();
  }
  if (opts_.events.finished) opts_.events.finished(*job, outcome, detail);
  return true;
}

void Worker::run(const std::atomic<bool>& stop, bool until_empty) {
  while (!stop) {
    bool ran = false;
    try {
      ran = run_one(&stop);
    } catch (const std::exception& e) {
      if (until_empty) throw;
      // A busy or unreadable database: say so and try again after the poll interval.
      std::fprintf(stderr, "furrow worker %s: %s\n", name_.c_str(), e.what());
    }
    if (ran) continue;
    if (until_empty) return;
    const auto until = std::chrono::steady_clock::now() + opts_.poll_interval;
    while (!stop && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::min<std::chrono::milliseconds>(opts_.poll_interval, std::chrono::milliseconds(50)));
  }
}

}  // namespace furrow::jobs
