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

std::vector<std::string> JobContext::take_checkpoints() {
  std::lock_guard lk(checkpoint_m_);
  return std::exchange(checkpoints_, {});
}

void JobContext::give_back_checkpoints(const std::vector<std::string>& paths) {
  std::lock_guard lk(checkpoint_m_);
  for (const auto& p : paths)  // unless the runner has named it again meanwhile
    if (std::find(checkpoints_.begin(), checkpoints_.end(), p) == checkpoints_.end()) checkpoints_.push_back(p);
}

void JobContext::report(double fraction, const std::string& checkpoint_path) {
  progress_ = std::min(1.0, std::max(0.0, fraction));
  if (!checkpoint_path.empty()) {
    std::lock_guard lk(checkpoint_m_);
    if (std::find(checkpoints_.begin(), checkpoints_.end(), checkpoint_path) == checkpoints_.end())
      checkpoints_.push_back(checkpoint_path);
  }
  if (stop_ || shutting_down()) throw JobStopped();
}

std::string default_worker_name() {
  static std::atomic<int> n{0};
  char host[128] = "host";
  gethostname(host, sizeof host - 1);
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + std::to_string(++n);
}

SqliteJobSource::SqliteJobSource(const std::filesystem::path& db_path, std::string worker, std::chrono::seconds stale_after,
                                 KindFilter kinds, std::int64_t only_id)
    : path_(db_path.string()), worker_(std::move(worker)), kinds_(kinds), only_id_(only_id), db_(db_path),
      queue_(db_, stale_after) {}

std::optional<Job> SqliteJobSource::claim() { return queue_.claim(worker_, kinds_, only_id_); }
bool SqliteJobSource::heartbeat(const Job& job, double progress, const std::string& checkpoint_path) {
  return queue_.heartbeat(job.id, job.worker, progress, checkpoint_path);
}
bool SqliteJobSource::complete(const Job& job, const RunnerResult& r) {
  return queue_.complete(job.id, job.worker, r.result_path, r.summary);
}
bool SqliteJobSource::fail(const Job& job, const std::string& error) { return queue_.fail(job.id, job.worker, error); }
bool SqliteJobSource::release(const Job& job) { return queue_.release(job.id, job.worker); }
std::optional<JobState> SqliteJobSource::state(const Job& job) {
  const auto j = queue_.get(job.id);
  return j ? std::optional(j->state) : std::nullopt;
}

Worker::Worker(std::filesystem::path db_path, std::string name, JobRunner runner, WorkerOptions opts)
    : name_(std::move(name)), runner_(std::move(runner)), opts_(std::move(opts)) {
  source_ = [db = std::move(db_path), worker = name_, stale = opts_.stale_after, kind = opts_.kinds, only = opts_.only_job] {
    return std::make_unique<SqliteJobSource>(db, worker, stale, kind, only);
  };
}

Worker::Worker(JobSourceFactory source, std::string name, JobRunner runner, WorkerOptions opts)
    : source_(std::move(source)), name_(std::move(name)), runner_(std::move(runner)), opts_(std::move(opts)) {}

bool Worker::run_one(const std::atomic<bool>* shutdown) {
  const auto q = source_();
  const auto job = q->claim();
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
      const auto hq = source_();
      std::unique_lock lk(m);
      while (!cv.wait_for(lk, opts_.heartbeat_interval, [&] { return finished; })) {
        const std::vector<std::string> cps = ctx.take_checkpoints();
        std::size_t sent = 0;  // checkpoints the queue has taken
        try {
          // One beat per checkpoint (a beat names one); a beat without any when there is none.
          bool held = true;
          if (cps.empty()) held = hq->heartbeat(*job, ctx.progress_.load(), "");
          for (; held && sent < cps.size(); ++sent) held = hq->heartbeat(*job, ctx.progress_.load(), cps[sent]);
          if (!held) ctx.stop_ = true;
        } catch (const Error&) {
          // A busy database is not a lost job; the next beat tries again with what is left.
          ctx.give_back_checkpoints({cps.begin() + std::ptrdiff_t(sent), cps.end()});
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
    std::optional<JobState> now;
    try {
      now = q->state(*job);
    } catch (const Error&) {
    }
    return now == JobState::cancelled ? std::string("cancelled") : std::string("lost");
  };

  std::string outcome, detail;
  try {
    // The directory may fail to appear (permissions, full disk): a failed job, not a dead worker.
    std::filesystem::create_directories(ctx.result_dir_);
    const RunnerResult r = runner_(*job, ctx);
    stop_beat();
    if (!ctx.stop_ && q->complete(*job, r)) {
      outcome = "done";
      detail = r.result_path;
    } else {
      q->fail(*job, "stopped");  // cancelled (or no longer ours: then this changes nothing)
      outcome = gone();
    }
  } catch (const JobStopped&) {
    stop_beat();
    if ((!ctx.stop_ && ctx.shutting_down()) || !beat_error.empty()) {
      detail = beat_error;
      if (q->release(*job)) {
        outcome = "released";
      } else {
        q->fail(*job, "cancelled");  // cancelled meanwhile (or no longer ours: no change)
        outcome = gone();
      }
    } else {
      q->fail(*job, "cancelled");
      outcome = gone();
    }
  } catch (const std::exception& e) {
    stop_beat();
    detail = e.what();
    bool failed = false;
    try {
      failed = q->fail(*job, e.what());
    } catch (const Error&) {
    }
    const auto now = failed ? q->state(*job) : std::nullopt;
    outcome = failed && now ? job_state_name(*now) : gone();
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
