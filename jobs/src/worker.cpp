#include "furrow/jobs/worker.hpp"

#include <unistd.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include "furrow/common/error.hpp"

namespace furrow::jobs {

void JobContext::report(double fraction, const std::string& checkpoint_path) {
  progress_ = std::min(1.0, std::max(0.0, fraction));
  if (!checkpoint_path.empty()) {
    checkpoint_ = checkpoint_path;
    checkpoint_new_ = true;
  }
  if (stop_) throw JobStopped();
}

std::string default_worker_name() {
  static std::atomic<int> n{0};
  char host[128] = "host";
  gethostname(host, sizeof host - 1);
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + std::to_string(++n);
}

Worker::Worker(std::filesystem::path db_path, std::string name, JobRunner runner, WorkerOptions opts)
    : db_path_(std::move(db_path)), name_(std::move(name)), runner_(std::move(runner)), opts_(std::move(opts)) {}

bool Worker::run_one() {
  sql::Database db(db_path_);
  JobQueue q(db, opts_.stale_after);
  const auto job = q.claim(name_);
  if (!job) return false;

  JobContext ctx;
  ctx.result_dir_ = opts_.result_dir / ("job-" + std::to_string(job->id));
  std::filesystem::create_directories(ctx.result_dir_);
  ctx.resume_from_ = job->checkpoint_path;
  ctx.progress_ = job->progress;

  // Heartbeat on its own connection and thread: the runner may sit in one long solver step.
  std::mutex m;
  std::condition_variable cv;
  bool finished = false;
  std::thread beat([&] {
    sql::Database hdb(db_path_);
    JobQueue hq(hdb, opts_.stale_after);
    std::unique_lock lk(m);
    while (!cv.wait_for(lk, opts_.heartbeat_interval, [&] { return finished; })) {
      std::string cp;
      if (ctx.checkpoint_new_.exchange(false)) cp = ctx.checkpoint_;
      try {
        if (!hq.heartbeat(job->id, name_, ctx.progress_.load(), cp)) ctx.stop_ = true;
      } catch (const Error&) {
        // A busy database is not a lost job; the next beat tries again.
      }
    }
  });
  auto stop_beat = [&] {
    {
      std::lock_guard lk(m);
      finished = true;
    }
    cv.notify_all();
    beat.join();
  };

  try {
    const RunnerResult r = runner_(*job, ctx);
    stop_beat();
    if (!ctx.stop_) q.complete(job->id, name_, r.result_path, r.summary);
    else q.fail(job->id, name_, "stopped");  // cancelled (or no longer ours: then this changes nothing)
  } catch (const JobStopped&) {
    stop_beat();
    q.fail(job->id, name_, "cancelled");
  } catch (const std::exception& e) {
    stop_beat();
    q.fail(job->id, name_, e.what());
  }
  return true;
}

void Worker::run(const std::atomic<bool>& stop) {
  while (!stop) {
    bool ran = false;
    try {
      ran = run_one();
    } catch (const Error& e) {
      std::fprintf(stderr, "furrow worker %s: %s\n", name_.c_str(), e.what());
    }
    if (!ran) std::this_thread::sleep_for(opts_.poll_interval);
  }
}

}  // namespace furrow::jobs
