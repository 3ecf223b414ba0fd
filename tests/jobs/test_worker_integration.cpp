// The simulation queue end to end with the real binary and the real DEM (`test` preset):
// replayed field runs queue one job per depth, the worker inside `furrow serve` runs them and
// links the results to the depth; cancel, and SIGTERM of a worker mid-job; kill -9 of a
// worker mid-job; two workers on one database.
//
// Soil beds are cached in $FURROW_BED_CACHE when set, else in the build tree, so the test
// preset's bed (a minute or two to settle) is built once for every test and every run.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"
#include "bed_cache.hpp"
#include "queue_helpers.hpp"
#include "support/child_process.hpp"
#include "support/daemon.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"

using namespace std::chrono_literals;
using furrow::testing::bed_cache;
using furrow::testing::ChildProcess;
using furrow::testing::run_command;
using furrow::testing::slurp;
using nlohmann::json;
using furrow::testing::job_in;
using furrow::testing::wait_for;

namespace {

const std::string F = FURROW_EXE;
// Long enough for a first job that has to settle the bed on a busy machine.
constexpr auto kFirstJob = 600s;

std::vector<furrow::jobs::Job> jobs_in(const std::string& db) {
  furrow::sql::Database d(db);
  return furrow::jobs::JobQueue(d).list();
}


// A recording made by the collector simulator and stored by `furrow replay` (which queues
// the simulation at its depth with the `test` preset).
void record_and_replay(const furrow::testing::TempDir& dir, const std::string& db, int depth, int repeat, int seed) {
  const std::string rec = dir.file("run-" + std::to_string(depth) + "-" + std::to_string(repeat) + ".bin");
  auto r = run_command(F + " collector-sim --depth-mm " + std::to_string(depth) + " --duration-s 4 --seed " +
                           std::to_string(seed) + " --out " + rec + " && " + F + " replay " + rec + " --db " + db +
                           " --depth-mm " + std::to_string(depth) + " --speed-mps 1 --repeat " + std::to_string(repeat) +
                           " --sim-preset test",
                       dir);
  ASSERT_EQ(r.status, 0) << r.err;
}

// Queues a job from the terminal, as a user would; returns its id.
std::int64_t enqueue(const furrow::testing::TempDir& dir, const std::string& db, int depth, double speed) {
  auto r = run_command(F + " sim --enqueue --db " + db + " --preset test --depth-mm " + std::to_string(depth) +
                           " --speed-mps " + std::to_string(speed),
                       dir);
  EXPECT_EQ(r.status, 0) << r.err;
  std::smatch m;
  if (!std::regex_search(r.out, m, std::regex(R"(job (\d+) queued)"))) {
    ADD_FAILURE() << "no job queued: " << r.out;
    return -1;
  }
  return std::stoll(m[1]);
}

std::vector<std::string> worker_args(const std::string& db, const std::string& results, std::vector<std::string> more) {
  std::vector<std::string> a = {"worker", "--db", db, "--result-dir", results, "--bed-cache", bed_cache(),
                                "--progress-every-s", "1"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

// The job ids a worker's log says it started.
std::set<std::int64_t> started_in(const std::string& log) {
  std::set<std::int64_t> ids;
  std::istringstream in(log);
  std::string line;
  const std::regex re(R"(^job (\d+) started: )");
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_search(line, m, re)) ids.insert(std::stoll(m[1]));
  return ids;
}

json get(const furrow::testing::Daemon& d, const std::string& target, int want = 200) {
  const auto r = furrow::web::http_request(d.endpoint(), "GET", target, "");
  EXPECT_EQ(r.status, want) << target << ": " << r.body;
  return json::parse(r.body);
}

}  // namespace

TEST(WorkerIntegration, ReplaysQueueOneJobPerDepthAndTheDaemonsWorkerLinksTheResults) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("field.db"), results = dir.file("results");
  record_and_replay(dir, db, 220, 1, 11);
  record_and_replay(dir, db, 180, 1, 12);
  auto queued = jobs_in(db);
  ASSERT_EQ(queued.size(), 2u) << "two depths, two jobs";
  record_and_replay(dir, db, 220, 2, 13);
  ASSERT_EQ(jobs_in(db).size(), 2u) << "a third run at a depth already queued adds no job";
  std::map<int, std::int64_t> job_at;
  for (const auto& j : queued) {
    EXPECT_EQ(j.state, "queued");
    EXPECT_EQ(j.params.preset, "test");
    EXPECT_DOUBLE_EQ(j.params.speed_setpoint_mps, 1.0);
    job_at[static_cast<int>(j.params.depth_setpoint_mm)] = j.id;
  }
  ASSERT_EQ(job_at.size(), 2u);
  ASSERT_TRUE(job_at.count(180) && job_at.count(220));

  // The daemon with its worker (the default), no source: API and worker only.
  const std::string cfg = dir.file("serve.json");
  std::ofstream(cfg) << json{{"result_dir", results}, {"bed_cache_dir", bed_cache()}, {"worker_threads", 2}}.dump();
  furrow::testing::Daemon d(F, {"--config", cfg, "--db", db, "--journal-dir", dir.file("journal"), "--port", "0"},
                            dir.file("serve.log"));

  // The API keeps answering while the DEM runs, and progress shows up as it goes.
  double slowest_s = 0;
  int polls_while_running = 0;
  bool saw_progress_mid_run = false;
  const bool finished = wait_for([&] {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = furrow::web::http_request(d.endpoint(), "GET", "/api/jobs", "");
    slowest_s = std::max(slowest_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (r.status != 200) return false;
    int done = 0;
    for (const auto& j : json::parse(r.body)) {
      if (j["state"] == "running") {
        ++polls_while_running;
        const double p = j["progress"];
        if (p > 0.31 && p < 1.0) saw_progress_mid_run = true;  // past the bed, inside the pass
      }
      done += j["state"] == "done";
    }
    return done == 2;
  }, kFirstJob, 200ms);
  ASSERT_TRUE(finished) << slurp(dir.file("serve.log"));
  EXPECT_GT(polls_while_running, 5);
  EXPECT_TRUE(saw_progress_mid_run) << "progress is written while the job runs";
  EXPECT_LT(slowest_s, 2.0) << "the API stalled while the DEM ran";
  std::printf("[   info   ] %d polls of /api/jobs while a job ran; slowest answer %.3f s\n", polls_while_running, slowest_s);

  // Results linked to the depths: the field runs and the job's summary, file on disk.
  std::map<int, double> simulated;
  for (const auto& [depth, id] : job_at) {
    const auto body = get(d, "/api/depths/" + std::to_string(depth));
    EXPECT_EQ(body["runs"].size(), depth == 220 ? 2u : 1u);
    ASSERT_TRUE(body["simulation"].is_object());
    const auto& sim = body["simulation"];
    EXPECT_EQ(sim["id"], id);
    EXPECT_EQ(sim["state"], "done");
    EXPECT_EQ(sim["completions"], 1);
    EXPECT_EQ(sim["attempts"], 1);
    EXPECT_DOUBLE_EQ(sim["summary"]["depth_mm"].get<double>(), depth);
    EXPECT_EQ(sim["summary"]["preset"], "test");
    EXPECT_EQ(sim["summary"]["resumed"], false);
    const double mean = sim["summary"]["steady_mean_n"];
    EXPECT_GT(mean, 0.0);
    simulated[depth] = mean;
    const std::string file = sim["result_path"];
    EXPECT_EQ(std::filesystem::path(file), std::filesystem::path(results) / ("job-" + std::to_string(id) + ".h5"));
    EXPECT_TRUE(std::filesystem::is_regular_file(file)) << file;
    EXPECT_GT(std::filesystem::file_size(file), 1000u);
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(results) / ("job-" + std::to_string(id) + ".ckpt.h5")))
        << "a finished job leaves no checkpoint";
  }
  EXPECT_NE(simulated[180], simulated[220]) << "each depth has its own simulation";
  const std::string log = slurp(dir.file("serve.log"));
  for (const auto& [depth, id] : job_at) {
    EXPECT_NE(log.find("furrow serve: worker: job " + std::to_string(id) + " started"), std::string::npos) << log;
    EXPECT_NE(log.find("furrow serve: worker: job " + std::to_string(id) + " done"), std::string::npos) << log;
  }
  const int status = d.stop(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

TEST(WorkerIntegration, CancelStopsARunningJobWithinSecondsTheWorkerGoesOnAndSigtermRequeuesItsJob) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("q.db"), results = dir.file("results");
  const auto slow = enqueue(dir, db, 220, 0.05);  // 6 s of simulated travel: minutes of wall time
  const auto quick = enqueue(dir, db, 180, 1.0);
  // A job whose override is not a setting of the preset fails with the key named.
  std::int64_t bad = 0;
  {
    furrow::sql::Database d(db);
    furrow::jobs::SimParams p;
    p.depth_setpoint_mm = 260;
    p.speed_setpoint_mps = 1.0;
    p.preset = "test";
    p.overrides = {{"bed", {{"sed", 2}}}};
    bad = furrow::jobs::JobQueue(d).enqueue(p).first;
  }
  const auto last = enqueue(dir, db, 240, 0.05);  // running when the worker is stopped
  ChildProcess w(F, worker_args(db, results, {"--threads", "2", "--name", "W", "--checkpoint-every-s", "1"}),
                 dir.file("worker.log"));
  ASSERT_TRUE(wait_for([&] {
    const auto j = job_in(db, slow);
    return j.state == "running" && j.progress > 0.31;
  }, kFirstJob)) << slurp(dir.file("worker.log"));

  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_command(F + " jobs --db " + db + " cancel " + std::to_string(slow), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("job " + std::to_string(slow) + ": running"), std::string::npos) << r.out;
  ASSERT_TRUE(wait_for([&] { return job_in(db, slow).state == "cancelled"; }, 10s, 50ms));
  const double stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(stop_s, 5.0);
  std::printf("[   info   ] cancelled job stopped %.2f s after `furrow jobs cancel`\n", stop_s);
  const auto cancelled = job_in(db, slow);
  EXPECT_LT(cancelled.progress, 0.9) << "stopped, not finished";
  EXPECT_EQ(cancelled.completions, 0);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(results) / ("job-" + std::to_string(slow) + ".h5")));

  // The worker goes on with the next jobs.
  ASSERT_TRUE(wait_for([&] { return job_in(db, quick).state == "done" && job_in(db, bad).state == "failed"; }, 120s))
      << slurp(dir.file("worker.log"));
  EXPECT_EQ(job_in(db, quick).completions, 1);
  const auto failed = job_in(db, bad);
  EXPECT_NE(failed.error.find("overrides.bed.sed"), std::string::npos) << failed.error;
  EXPECT_EQ(failed.completions, 0);

  // SIGTERM while a job runs: the worker exits at once and the job is queued again with its
  // checkpoint, for the next worker to resume.
  ASSERT_TRUE(wait_for([&] {
    const auto j = job_in(db, last);
    return j.state == "running" && !j.checkpoint_path.empty();
  }, 60s)) << slurp(dir.file("worker.log"));
  const auto t1 = std::chrono::steady_clock::now();
  const int status = w.stop(SIGTERM);
  EXPECT_LT(std::chrono::steady_clock::now() - t1, 5s);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  const auto released = job_in(db, last);
  EXPECT_EQ(released.state, "queued");
  EXPECT_EQ(released.worker, "");
  EXPECT_GT(released.progress, 0.3);
  EXPECT_TRUE(std::filesystem::is_regular_file(released.checkpoint_path)) << released.checkpoint_path;
  const std::string log = slurp(dir.file("worker.log"));
  EXPECT_NE(log.find("job " + std::to_string(last) + " released"), std::string::npos) << log;
  EXPECT_NE(log.find("job " + std::to_string(slow) + " cancelled"), std::string::npos) << log;
  EXPECT_NE(log.find("job " + std::to_string(quick) + " done"), std::string::npos) << log;
  EXPECT_NE(log.find("job " + std::to_string(bad) + " failed"), std::string::npos) << log;
  EXPECT_NE(log.find("furrow worker W: stopped"), std::string::npos) << log;
}

TEST(WorkerIntegration, KillNineMidJobThenANewWorkerTakesItBackFromItsCheckpointAndFinishesItOnce) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("q.db"), results = dir.file("results");
  const auto id = enqueue(dir, db, 220, 0.5);
  furrow::jobs::Job at_kill;
  {
    ChildProcess a(F, worker_args(db, results, {"--threads", "2", "--name", "A", "--checkpoint-every-s", "1"}),
                   dir.file("a.log"));
    ASSERT_TRUE(wait_for([&] {
      const auto j = job_in(db, id);
      return j.state == "running" && !j.checkpoint_path.empty() && j.progress > 0.4;
    }, kFirstJob)) << slurp(dir.file("a.log"));
    const int status = a.stop(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    at_kill = job_in(db, id);
  }
  EXPECT_EQ(at_kill.state, "running") << "nobody told the queue";
  EXPECT_EQ(at_kill.worker, "A");
  EXPECT_EQ(at_kill.attempts, 1);
  EXPECT_LT(at_kill.progress, 1.0);
  ASSERT_TRUE(std::filesystem::is_regular_file(at_kill.checkpoint_path)) << at_kill.checkpoint_path;

  const auto killed_at = std::chrono::steady_clock::now();
  ChildProcess b(F, worker_args(db, results, {"--threads", "2", "--name", "B", "--stale-after-s", "3"}), dir.file("b.log"));
  ASSERT_TRUE(wait_for([&] { return job_in(db, id).worker == "B"; }, 30s)) << slurp(dir.file("b.log"));
  EXPECT_GE(std::chrono::steady_clock::now() - killed_at, 2s) << "taken back only once A's heartbeat went stale";
  ASSERT_TRUE(wait_for([&] { return job_in(db, id).state == "done"; }, 300s)) << slurp(dir.file("b.log"));
  const int status = b.stop(SIGTERM);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;

  const auto done = job_in(db, id);
  EXPECT_EQ(done.completions, 1) << "ran to completion exactly once";
  EXPECT_EQ(done.attempts, 2);
  EXPECT_EQ(done.worker, "B");
  EXPECT_EQ(done.summary["resumed"], true) << "B went on from A's checkpoint";
  EXPECT_TRUE(std::filesystem::is_regular_file(done.result_path));
  const std::string blog = slurp(dir.file("b.log"));
  EXPECT_NE(blog.find("job " + std::to_string(id) + " started: 220 mm, 0.50 m/s, preset test (attempt 2), checkpoint "),
            std::string::npos) << blog;
  EXPECT_EQ(started_in(slurp(dir.file("a.log"))), std::set<std::int64_t>{id});
}

TEST(WorkerIntegration, TwoWorkersOnOneDatabaseNeverRunTheSameJob) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("q.db"), results = dir.file("results");
  std::set<std::int64_t> all;
  for (int depth : {170, 190, 210, 230}) all.insert(enqueue(dir, db, depth, 1.0));
  ASSERT_EQ(all.size(), 4u);
  ChildProcess a(F, worker_args(db, results, {"--threads", "1", "--name", "A", "--once"}), dir.file("a.log"));
  ChildProcess b(F, worker_args(db, results, {"--threads", "1", "--name", "B", "--once"}), dir.file("b.log"));
  // --once: each exits when nothing is left to claim.
  const auto sa = a.wait_exit(kFirstJob), sb = b.wait_exit(kFirstJob);
  ASSERT_TRUE(sa && sb) << slurp(dir.file("a.log")) << slurp(dir.file("b.log"));
  EXPECT_TRUE(WIFEXITED(*sa) && WEXITSTATUS(*sa) == 0);
  EXPECT_TRUE(WIFEXITED(*sb) && WEXITSTATUS(*sb) == 0);

  const auto by_a = started_in(slurp(dir.file("a.log"))), by_b = started_in(slurp(dir.file("b.log")));
  EXPECT_FALSE(by_a.empty()) << "both workers took jobs";
  EXPECT_FALSE(by_b.empty()) << "both workers took jobs";
  std::set<std::int64_t> seen = by_a;
  for (auto id : by_b) EXPECT_TRUE(seen.insert(id).second) << "job " << id << " started by both workers";
  EXPECT_EQ(seen, all);
  for (const auto& j : jobs_in(db)) {
    EXPECT_EQ(j.state, "done") << "job " << j.id;
    EXPECT_EQ(j.completions, 1) << "job " << j.id;
    EXPECT_EQ(j.attempts, 1) << "job " << j.id << " was claimed more than once";
    EXPECT_EQ(j.worker, by_a.count(j.id) ? "A" : "B") << "job " << j.id;
    EXPECT_TRUE(std::filesystem::is_regular_file(j.result_path)) << j.result_path;
  }
}
