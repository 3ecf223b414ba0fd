// Replicas side by side (campaign::run_replicas, docs/calibration.md "Replicas"): two replicas of
// a short `test`-preset pass run at once, a thread each, give the same files as run one after
// another, bit for bit: every recorded series and every summary figure but the wall time; and
// so does a pass job of two replicas run by a worker (the job runner's own replica path).
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>

#include "bed_cache.hpp"
#include "furrow/campaign/sim_runner.hpp"
#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/worker.hpp"
#include "furrow/sim_result/pass_result.hpp"
#include "furrow/store/run_store.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;

namespace {

// The test preset's bed (the fixture's cache) with a 0.15 m pass: seconds a pass.
simlink::SimRequest short_pass(const std::filesystem::path& out) {
  simlink::SimRequest rq;
  rq.depth_mm = 150;
  rq.speed_mps = 1.0;
  rq.preset = simlink::SimPreset::load("test");
  rq.preset.travel_m = 0.15;
  rq.out = out;
  rq.bed_cache_dir = furrow::testing::bed_cache();
  rq.threads = 2;  // two side by side, a thread each (the same on any machine)
  return rq;
}

nlohmann::json without_wall_time(const simlink::PassSummary& p) {
  nlohmann::json j = p.to_json();
  j.erase("wall_time_s");
  j.erase("file");
  return j;
}

}  // namespace

TEST(Replicas, SideBySideGiveTheSameCurvesAndSummariesAsOneAfterAnother) {
  furrow::testing::TempDir dir;
  campaign::ReplicaOptions one_by_one;
  one_by_one.concurrent = 1;
  const auto seq = campaign::run_replicas(short_pass(dir.path() / "seq" / "p.h5"), 2, {}, one_by_one);

  simlink::SimRequest rq = short_pass(dir.path() / "par" / "p.h5");
  std::mutex m;
  std::vector<double> fractions;
  std::atomic<int> inside{0};
  bool overlapped = false;
  rq.progress = [&](double f, const std::string&) {
    if (++inside > 1) overlapped = true;
    {
      std::lock_guard lk(m);
      fractions.push_back(f);
    }
    --inside;
  };
  ASSERT_EQ(campaign::replica_plan(rq.threads, 2).concurrent, 2);
  const auto par = campaign::run_replicas(rq, 2);

  ASSERT_EQ(seq.passes.size(), 2u);
  ASSERT_EQ(par.passes.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE("replica " + std::to_string(k));
    const auto a = simlink::PassResult::read(seq.passes[std::size_t(k)].file);
    const auto b = simlink::PassResult::read(par.passes[std::size_t(k)].file);
    ASSERT_GT(a.draft_n.size(), 50u);
    EXPECT_EQ(a.time_s, b.time_s);
    EXPECT_EQ(a.tool_x_m, b.tool_x_m);
    EXPECT_EQ(a.draft_n, b.draft_n);  // exactly: the engine is deterministic over thread counts
    EXPECT_EQ(a.vertical_n, b.vertical_n);
    EXPECT_EQ(a.lateral_n, b.lateral_n);
    EXPECT_EQ(a.bonds_broken, b.bonds_broken);
    EXPECT_EQ(a.far_wall_n, b.far_wall_n);
    EXPECT_EQ(a.bin_drag_n, b.bin_drag_n);
    EXPECT_EQ(a.steady_mean_n, b.steady_mean_n);
    EXPECT_EQ(without_wall_time(seq.passes[std::size_t(k)]), without_wall_time(par.passes[std::size_t(k)]));
  }
  // The two replicas are two arrangements (the bed and its mirror), not one pass twice.
  EXPECT_NE(seq.passes[0].steady_mean_n, seq.passes[1].steady_mean_n);
  EXPECT_EQ(seq.mean_n, par.mean_n);
  EXPECT_EQ(seq.spread_n, par.spread_n);

  // One combined fraction, from one thread at a time, never going back, ending at 1.
  EXPECT_FALSE(overlapped);
  ASSERT_FALSE(fractions.empty());
  for (std::size_t i = 1; i < fractions.size(); ++i) EXPECT_GE(fractions[i], fractions[i - 1]);
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
}

namespace {
// A worker on its own queue runs one two-replica pass job; its replica files and summary.
struct JobRun {
  std::vector<simlink::PassResult> files;
  nlohmann::json summary;
  std::string state;
};
JobRun run_pass_job(const furrow::testing::TempDir& dir, const std::string& name, int concurrent, double travel_m = 0.15,
                    const std::string& results = "") {
  const std::string db = dir.file(name + ".db");
  store::RunStore st(db);
  jobs::SimParams p;
  p.depth_setpoint_mm = 150;
  p.speed_setpoint_mps = 1.0;
  p.preset = "test";
  p.overrides = {{"travel_m", travel_m}};
  p.replicas = 2;
  const auto id = jobs::JobQueue(st.db()).enqueue(p).first;
  campaign::SimRunnerOptions o;
  o.result_dir = dir.path() / (results.empty() ? name : results);
  o.bed_cache_dir = furrow::testing::bed_cache();
  o.threads = 2;
  o.concurrent_replicas = concurrent;
  jobs::WorkerOptions wo;
  wo.result_dir = o.result_dir;
  jobs::Worker w(db, name, campaign::make_sim_runner(o), wo);
  EXPECT_TRUE(w.run_one());
  const auto job = *jobs::JobQueue(st.db()).get(id);
  JobRun r;
  r.state = jobs::job_state_name(job.state);
  r.summary = job.summary;
  for (int k = 0; k < 2; ++k) r.files.push_back(simlink::PassResult::read(campaign::replica_file(job.result_path, k)));
  return r;
}
}  // namespace

TEST(Replicas, AResultLeftByAnotherStoresJobOfTheSameNumberIsNotTakenForThisOnes) {
  // Two stores, one result directory (the demo run again on a fresh database): both first
  // jobs are job 1, so their files have one name. The second job's pass (another travel) must
  // run, not read back the first's result as a replica an earlier attempt finished.
  furrow::testing::TempDir dir;
  const JobRun a = run_pass_job(dir, "a", 1, 0.15, "shared"), b = run_pass_job(dir, "b", 1, 0.12, "shared");
  ASSERT_EQ(a.state, "done");
  ASSERT_EQ(b.state, "done") << b.summary.dump(1);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NE(a.files[k].draft_n.size(), b.files[k].draft_n.size()) << "replica " << k << " was read back, not run";
    EXPECT_NE(a.files[k].preset_json, b.files[k].preset_json);
  }
}

TEST(Replicas, APassJobsReplicasSideBySideGiveWhatTheyGaveOneAfterAnother) {
  furrow::testing::TempDir dir;
  const JobRun seq = run_pass_job(dir, "seq", 1), par = run_pass_job(dir, "par", 0);
  ASSERT_EQ(seq.state, "done");
  ASSERT_EQ(par.state, "done") << par.summary.dump(1);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(seq.files[k].draft_n, par.files[k].draft_n) << "replica " << k;
    EXPECT_EQ(seq.files[k].steady_mean_n, par.files[k].steady_mean_n) << "replica " << k;
  }
  EXPECT_EQ(seq.summary.at("replicas").size(), 2u);
  EXPECT_EQ(seq.summary.at("replica_mean_n"), par.summary.at("replica_mean_n"));
  EXPECT_EQ(seq.summary.at("replica_spread_n"), par.summary.at("replica_spread_n"));
}
