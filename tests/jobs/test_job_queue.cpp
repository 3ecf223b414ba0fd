// The job queue on a real SQLite file, with real threads and connections.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <thread>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/jobs/worker.hpp"
#include "furrow/store/run_store.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::jobs;
using namespace std::chrono_literals;

namespace {
SimParams at(double depth, std::string preset = "test") {
  SimParams p;
  p.depth_setpoint_mm = depth;
  p.speed_setpoint_mps = 1.0;
  p.preset = std::move(preset);
  return p;
}
std::string fresh_db(const furrow::testing::TempDir& dir) {
  store::RunStore st(dir.file("q.db"));  // applies the migrations, v3 included
  return dir.file("q.db");
}
}  // namespace

TEST(JobQueue, OneLiveJobPerParameterSet) {
  furrow::testing::TempDir dir;
  sql::Database db(fresh_db(dir));
  JobQueue q(db);
  // Six field runs at three depths give three jobs.
  std::set<std::int64_t> ids;
  int added = 0;
  for (int rep = 0; rep < 2; ++rep)
    for (double d : {180.0, 220.0, 260.0}) {
      const auto [id, is_new] = q.enqueue(at(d));
      ids.insert(id);
      added += is_new;
    }
  EXPECT_EQ(ids.size(), 3u);
  EXPECT_EQ(added, 3);
  EXPECT_EQ(q.list().size(), 3u);
  EXPECT_NE(at(180).hash(), at(180, "quick").hash());
  EXPECT_EQ(at(180).hash(), SimParams::from_json(at(180).to_json()).hash());
}

TEST(JobQueue, TwoWorkersNeverClaimTheSameJob) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  {
    sql::Database db(path);
    JobQueue q(db);
    for (int i = 0; i < 60; ++i) q.enqueue(at(100 + i));
  }
  std::vector<std::int64_t> a, b;
  auto grab = [&](std::vector<std::int64_t>& mine, const std::string& name) {
    sql::Database db(path);  // each worker its own connection, as two processes would have
    JobQueue q(db);
    while (auto j = q.claim(name)) mine.push_back(j->id);
  };
  std::thread ta(grab, std::ref(a), "A"), tb(grab, std::ref(b), "B");
  ta.join();
  tb.join();
  std::set<std::int64_t> all(a.begin(), a.end());
  for (auto id : b) EXPECT_TRUE(all.insert(id).second) << "job " << id << " claimed twice";
  EXPECT_EQ(all.size(), 60u);
}

TEST(JobQueue, StaleJobIsTakenBackAndTheOldWorkerCannotFinishIt) {
  furrow::testing::TempDir dir;
  sql::Database db(fresh_db(dir));
  JobQueue q(db, 1s);
  const auto id = q.enqueue(at(220)).first;
  ASSERT_EQ(q.claim("A")->id, id);
  EXPECT_FALSE(q.claim("B")) << "A's heartbeat is fresh";
  std::this_thread::sleep_for(1200ms);  // A died: no heartbeat for longer than stale_after
  const auto j = q.claim("B");
  ASSERT_TRUE(j);
  EXPECT_EQ(j->id, id);
  EXPECT_EQ(j->attempts, 2);
  EXPECT_FALSE(q.heartbeat(id, "A", 0.5)) << "A no longer holds it";
  EXPECT_TRUE(q.heartbeat(id, "B", 0.5, "job-1.ckpt.h5"));
  EXPECT_EQ(q.get(id)->checkpoint_path, "job-1.ckpt.h5");
  EXPECT_FALSE(q.complete(id, "A", "a.h5", {}));
  EXPECT_TRUE(q.complete(id, "B", "b.h5", {{"steady_mean_draft_n", 3630.0}}));
  const auto done = q.get(id);
  EXPECT_EQ(done->state, "done");
  EXPECT_EQ(done->completions, 1);
  EXPECT_EQ(done->result_path, "b.h5");
  EXPECT_EQ(done->checkpoint_path, "") << "the runner deletes the checkpoint once the result is written";
  EXPECT_FALSE(q.enqueue(at(220)).second) << "a done job still counts";
}

TEST(JobQueue, CancelAndRetry) {
  furrow::testing::TempDir dir;
  sql::Database db(fresh_db(dir));
  JobQueue q(db);
  const auto id = q.enqueue(at(180)).first;
  EXPECT_EQ(q.cancel(id).state, "cancelled");
  EXPECT_THROW(q.cancel(id), Error);
  EXPECT_TRUE(q.enqueue(at(180)).second) << "a cancelled job does not block a new one";
  EXPECT_THROW(q.retry(id), Error) << "the new job with the same parameters is live";
  const auto id2 = q.enqueue(at(260)).first;
  ASSERT_TRUE(q.claim("W"));  // takes the oldest queued: the new 180 mm job
  ASSERT_TRUE(q.claim("W"));
  EXPECT_TRUE(q.fail(id2, "W", "bed generation diverged"));
  EXPECT_EQ(q.get(id2)->state, "failed");
  EXPECT_EQ(q.get(id2)->error, "bed generation diverged");
  EXPECT_EQ(q.retry(id2).state, "queued");
  EXPECT_THROW(q.retry(id2), Error);
  EXPECT_THROW(q.cancel(999), Error);
}

TEST(Worker, RunsAJobWithProgressAndStopsWhenCancelled) {
  furrow::testing::TempDir dir;
  const auto path = fresh_db(dir);
  WorkerOptions o;
  o.heartbeat_interval = 50ms;
  o.result_dir = dir.path() / "results";
  std::atomic<int> steps{0};
  // A runner that integrates something real for `n` steps, reporting as it goes.
  Worker w(path, "W1", [&](const Job& j, JobContext& ctx) {
    const int n = j.params.depth_setpoint_mm > 500 ? 1'000'000 : 20;
    double x = 0;
    for (int i = 0; i < n; ++i) {
      x += 1.0 / (1.0 + i);
      ++steps;
      std::this_thread::sleep_for(5ms);
      ctx.report(double(i + 1) / n);
    }
    return RunnerResult{(ctx.result_dir() / "r.h5").string(), {{"harmonic", x}}};
  }, o);
  {
    sql::Database db(path);
    JobQueue q(db);
    q.enqueue(at(220));
  }
  EXPECT_TRUE(w.run_one());
  EXPECT_FALSE(w.run_one()) << "nothing left";
  sql::Database db(path);
  JobQueue q(db);
  auto j = q.list().at(0);
  EXPECT_EQ(j.state, "done");
  EXPECT_DOUBLE_EQ(j.progress, 1.0);
  EXPECT_NEAR(j.summary["harmonic"].get<double>(), 3.5977, 1e-4);  // H_20
  EXPECT_EQ(j.completions, 1);

  // A long job, cancelled while it runs: the worker stops within a few heartbeats.
  const auto long_id = q.enqueue(at(1000)).first;
  std::thread t([&] { w.run_one(); });
  for (int i = 0; i < 100 && q.get(long_id)->state != "running"; ++i) std::this_thread::sleep_for(10ms);
  std::this_thread::sleep_for(200ms);
  q.cancel(long_id);
  const auto t0 = std::chrono::steady_clock::now();
  t.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_EQ(q.get(long_id)->state, "cancelled");
  EXPECT_GT(q.get(long_id)->progress, 0.0);
}

TEST(Sweep, GridValuesFromRangesAndListsAndTheirErrors) {
  EXPECT_EQ(parse_grid_values("150:300:30", "--depths"), (std::vector<double>{150, 180, 210, 240, 270, 300}));
  EXPECT_EQ(parse_grid_values("0.8,1.0,1.2", "--speeds"), (std::vector<double>{0.8, 1.0, 1.2}));
  EXPECT_EQ(parse_grid_values("220", "--depths"), (std::vector<double>{220}));
  // 0.1 steps land on TO despite rounding (0.8 + 4 x 0.1 is 1.2000000000000002).
  EXPECT_EQ(parse_grid_values("0.8:1.2:0.1", "--speeds").size(), 5u);
  for (const char* bad : {"300:150:30", "150:300:0", "150:300", "1:2:3:4", "x", "150,,180", "1:100000:1"}) {
    try {
      parse_grid_values(bad, "--depths");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("--depths"), std::string::npos) << e.what();
    }
  }
}

// A step too small to move the value: (TO - FROM) / STEP is 0, so the count check passes, and the
// old loop pushed 150 until memory ran out. Run in a child with a time and memory limit, so the
// old behaviour fails the test instead of taking the machine down.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FURROW_TEST_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define FURROW_TEST_UNDER_ASAN 1
#endif
namespace {
// In a child of a death test: at most 5 s and 1 GiB, then exit 3 with the error on stderr.
[[noreturn]] void parse_depths_limited(const char* text) {
  alarm(5);
#ifndef FURROW_TEST_UNDER_ASAN  // ASan reserves terabytes of shadow address space: the alarm alone then
  rlimit mem{};
  mem.rlim_cur = mem.rlim_max = rlim_t(1) << 30;
  setrlimit(RLIMIT_AS, &mem);
#endif
  try {
    parse_grid_values(text, "--depths");
  } catch (const furrow::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    std::exit(3);
  }
  std::exit(0);
}
}  // namespace

TEST(Sweep, AStepThatDoesNotAdvanceTheValueIsAnErrorNamingTheOptionAndTheStep) {
  for (const char* bad : {"150:150:1e-300", "1e17:1e17:1"})
    EXPECT_EXIT(parse_depths_limited(bad), ::testing::ExitedWithCode(3), "error: --depths: .*the step 1(e-300)? ") << bad;
  // A small step that does advance is still a range (or too many values, as before).
  EXPECT_EQ(parse_grid_values("150:150:1e-10", "--depths"), (std::vector<double>{150}));
  EXPECT_THROW(parse_grid_values("150:151:1e-10", "--depths"), furrow::Error);
}

TEST(Sweep, QueuesEveryPointOnceAndFindsEachPointsNewestJob) {
  furrow::testing::TempDir dir;
  store::RunStore st(fresh_db(dir));
  JobQueue q(st.db());
  // A point the study already queued is not queued again.
  SimParams existing;
  existing.depth_setpoint_mm = 220;
  existing.speed_setpoint_mps = 1.0;
  existing.preset = "test";
  const auto [existing_id, fresh] = q.enqueue(existing);
  ASSERT_TRUE(fresh);
  SweepSpec spec;
  spec.depths_mm = {180, 220, 260};
  spec.speeds_mps = {0.8, 1.0};
  spec.preset = "test";
  Sweeps sweeps(st.db());
  const auto [s1, added1] = sweeps.add(spec, "");
  EXPECT_EQ(added1, 5);
  EXPECT_EQ(s1.name, "sweep " + std::to_string(s1.id));
  EXPECT_EQ(q.list().size(), 6u);
  const auto [s2, added2] = sweeps.add(spec, "again");
  EXPECT_EQ(added2, 0) << "the same grid queues nothing new";
  EXPECT_EQ(q.list().size(), 6u);
  EXPECT_EQ(sweeps.list().size(), 2u);
  EXPECT_EQ(sweeps.get(s2.id)->name, "again");
  EXPECT_EQ(sweeps.get(s2.id)->spec.speeds_mps, spec.speeds_mps);
  EXPECT_EQ(q.newest_with(spec.point(220, 1.0))->id, existing_id);
  // A point run again after a failure is found as its newest job.
  const auto c = q.claim("w");
  ASSERT_TRUE(c);
  q.fail(c->id, "w", "boom");
  const auto [again, fresh_again] = q.enqueue(c->params);
  ASSERT_TRUE(fresh_again);
  EXPECT_EQ(q.newest_with(c->params)->id, again);
  // Bad grids are refused before anything is queued.
  spec.replicas = 0;
  EXPECT_THROW(sweeps.add(spec, ""), furrow::Error);
  spec.replicas = 1;
  spec.depths_mm = {0};
  EXPECT_THROW(sweeps.add(spec, ""), furrow::Error);
  EXPECT_EQ(q.list().size(), 7u);
}
