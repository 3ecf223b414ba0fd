// The worker loop with small fake runners: shutdown gives the job back with its checkpoint,
// a job taken back by another worker is not finished twice, errors are kept, events reported.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/worker.hpp"
#include "furrow/store/run_store.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::jobs;
using namespace std::chrono_literals;

namespace {

std::string fresh_db(const furrow::testing::TempDir& dir) {
  store::RunStore st(dir.file("w.db"));
  return dir.file("w.db");
}

std::int64_t enqueue(const std::string& path, double depth) {
  sql::Database db(path);
  JobQueue q(db);
  SimParams p;
  p.depth_setpoint_mm = depth;
  p.speed_setpoint_mps = 1.0;
  p.preset = "test";
  return q.enqueue(p).first;
}

Job job(const std::string& path, std::int64_t id) {
  sql::Database db(path);
  JobQueue q(db);
  return *q.get(id);
}

template <class Pred>
bool wait_for(Pred&& pred, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return pred();
}

// Records the worker's events.
struct Log {
  std::mutex m;
  std::vector<std::string> lines;
  WorkerEvents events() {
    return {[this](const Job& j) {
              std::lock_guard lk(m);
              lines.push_back("started " + std::to_string(j.id));
            },
            [this](const Job& j, const std::string& outcome, const std::string& detail) {
              std::lock_guard lk(m);
              lines.push_back(outcome + " " + std::to_string(j.id) + (detail.empty() ? "" : " " + detail));
            }};
  }
  std::vector<std::string> get() {
    std::lock_guard lk(m);
    return lines;
  }
};

// Runs until stopped, writing a "checkpoint" after a few steps.
RunnerResult endless(const Job&, JobContext& ctx, const std::string& checkpoint) {
  for (int i = 0;; ++i) {
    std::this_thread::sleep_for(5ms);
    ctx.report(std::min(0.9, 0.01 * i), i == 5 ? checkpoint : "");
  }
}

}  // namespace

TEST(Worker, ShutdownPutsTheJobBackWithItsCheckpointAndTheNextWorkerResumes) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  const auto id = enqueue(path, 220);
  const std::string cp = dir.file("job.ckpt.h5");
  Log log;
  WorkerOptions o;
  o.heartbeat_interval = 30ms;
  o.poll_interval = 2s;  // the stop must not wait for a poll to end
  o.result_dir = dir.path() / "res";
  o.events = log.events();
  Worker a(path, "A", [&](const Job& j, JobContext& ctx) { return endless(j, ctx, cp); }, o);
  std::atomic<bool> stop{false};
  std::thread t([&] { a.run(stop); });
  ASSERT_TRUE(wait_for([&] { return job(path, id).checkpoint_path == cp; }, 5s)) << "the heartbeat records the checkpoint";
  stop = true;
  const auto t0 = std::chrono::steady_clock::now();
  t.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  const auto back = job(path, id);
  EXPECT_EQ(back.state, "queued");
  EXPECT_EQ(back.worker, "");
  EXPECT_EQ(back.checkpoint_path, cp);
  EXPECT_GT(back.progress, 0.0);
  EXPECT_EQ(back.completions, 0);
  EXPECT_TRUE(std::filesystem::is_directory(dir.path() / "res"));
  EXPECT_EQ(log.get(), (std::vector<std::string>{"started " + std::to_string(id), "released " + std::to_string(id)}));

  std::string resumed_from;
  Worker b(path, "B", [&](const Job&, JobContext& ctx) {
    resumed_from = ctx.resume_from();
    ctx.report(1.0);
    return RunnerResult{(ctx.result_dir() / "r.h5").string(), {{"resumed", true}}};
  }, o);
  EXPECT_TRUE(b.run_one());
  EXPECT_EQ(resumed_from, cp);
  const auto done = job(path, id);
  EXPECT_EQ(done.state, "done");
  EXPECT_EQ(done.worker, "B");
  EXPECT_EQ(done.attempts, 2);
  EXPECT_EQ(done.completions, 1);
  EXPECT_EQ(done.result_path, (dir.path() / "res" / "r.h5").string());
}

TEST(Worker, AJobTakenBackIsLostToTheOldWorkerAndFinishedOnce) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  const auto id = enqueue(path, 180);
  Log log;
  WorkerOptions o;
  o.heartbeat_interval = 50ms;
  o.result_dir = dir.path();
  o.events = log.events();
  Worker a(path, "A", [&](const Job& j, JobContext& ctx) { return endless(j, ctx, ""); }, o);
  std::thread t([&] { EXPECT_TRUE(a.run_one()); });
  ASSERT_TRUE(wait_for([&] { return job(path, id).state == "running"; }, 5s));
  {
    // Another worker that thinks every heartbeat stale takes the job.
    sql::Database db(path);
    JobQueue q(db, 0s);
    const auto j = q.claim("B");
    ASSERT_TRUE(j);
    EXPECT_EQ(j->id, id);
  }
  const auto t0 = std::chrono::steady_clock::now();
  t.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s) << "A notices at its next heartbeat";
  EXPECT_EQ(log.get().back(), "lost " + std::to_string(id));
  auto now = job(path, id);
  EXPECT_EQ(now.state, "running") << "A's stop must not touch B's job";
  EXPECT_EQ(now.worker, "B");
  sql::Database db(path);
  JobQueue q(db);
  EXPECT_TRUE(q.complete(id, "B", "b.h5", {}));
  EXPECT_EQ(q.get(id)->completions, 1);
}

TEST(Worker, ARunnerErrorFailsTheJobAndKeepsTheMessage) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  const auto id = enqueue(path, 260);
  Log log;
  WorkerOptions o;
  o.result_dir = dir.path();
  o.events = log.events();
  Worker w(path, "W", [](const Job&, JobContext& ctx) -> RunnerResult {
    ctx.report(0.25);
    throw std::runtime_error("bed settling did not converge");
  }, o);
  std::atomic<bool> stop{false};
  w.run(stop, /*until_empty=*/true);  // returns once the queue is empty
  const auto j = job(path, id);
  EXPECT_EQ(j.state, "failed");
  EXPECT_EQ(j.error, "bed settling did not converge");
  EXPECT_EQ(j.completions, 0);
  EXPECT_EQ(log.get().back(), "failed " + std::to_string(id) + " bed settling did not converge");
}

TEST(Worker, ACancelledJobEndsCancelledAndTheWorkerGoesOn) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  const auto first = enqueue(path, 200), second = enqueue(path, 240);
  Log log;
  WorkerOptions o;
  o.heartbeat_interval = 30ms;
  o.poll_interval = 20ms;
  o.result_dir = dir.path();
  o.events = log.events();
  Worker w(path, "W", [&](const Job& j, JobContext& ctx) {
    if (j.id == first) return endless(j, ctx, "");
    ctx.report(1.0);
    return RunnerResult{"second.h5", {}};
  }, o);
  std::atomic<bool> stop{false};
  std::thread t([&] { w.run(stop); });
  ASSERT_TRUE(wait_for([&] { return job(path, first).state == "running"; }, 5s));
  {
    sql::Database db(path);
    JobQueue(db).cancel(first);
  }
  EXPECT_TRUE(wait_for([&] { return job(path, second).state == "done"; }, 5s));
  stop = true;
  t.join();
  EXPECT_EQ(job(path, first).state, "cancelled");
  const auto lines = log.get();
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1], "cancelled " + std::to_string(first));
  EXPECT_EQ(lines[3], "done " + std::to_string(second) + " second.h5");
}

namespace {
// A queue of one job that records each heartbeat's checkpoint.
struct RecordingSource final : JobSource {
  std::shared_ptr<std::mutex> m;
  std::shared_ptr<std::vector<std::string>> beats;
  std::shared_ptr<std::atomic<bool>> claimed;
  std::optional<Job> claim() override {
    if (claimed->exchange(true)) return std::nullopt;
    Job j;
    j.id = 1;
    j.worker = "W";
    return j;
  }
  bool heartbeat(const Job&, double, const std::string& checkpoint_path) override {
    std::lock_guard lk(*m);
    if (!checkpoint_path.empty()) beats->push_back(checkpoint_path);
    return true;
  }
  bool complete(const Job&, const RunnerResult&) override { return true; }
  bool fail(const Job&, const std::string&) override { return true; }
  bool release(const Job&) override { return true; }
  std::optional<JobState> state(const Job&) override { return JobState::done; }
  std::string where() const override { return "memory"; }
};
}  // namespace

TEST(Worker, TwoCheckpointsNamedWithinOneBeatAreBothHandedToTheQueue) {
  // Replicas side by side (campaign::run_replicas) checkpoint at nearly the same moment: the
  // second path must not replace the first before the heartbeat has taken it.
  auto m = std::make_shared<std::mutex>();
  auto beats = std::make_shared<std::vector<std::string>>();
  auto claimed = std::make_shared<std::atomic<bool>>(false);
  furrow::testing::TempDir dir;
  WorkerOptions o;
  o.heartbeat_interval = 20ms;
  o.result_dir = dir.path() / "res";
  Worker w([=] {
    auto s = std::make_unique<RecordingSource>();
    s->m = m, s->beats = beats, s->claimed = claimed;
    return s;
  }, "W", [](const Job&, JobContext& ctx) {
    std::thread a([&] { ctx.report(0.1, "job-1.ckpt.h5"); });
    std::thread b([&] { ctx.report(0.2, "job-1-r2.ckpt.h5"); });
    a.join(), b.join();
    std::this_thread::sleep_for(120ms);  // a few beats
    return RunnerResult{"r.h5", {}};
  }, o);
  EXPECT_TRUE(w.run_one());
  std::lock_guard lk(*m);
  std::vector<std::string> got = *beats;
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::string>{"job-1-r2.ckpt.h5", "job-1.ckpt.h5"}));
}
