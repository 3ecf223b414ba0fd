// A job's parameters as a simulation request: preset, tool, overrides (a merge-patch whose
// every key must be a setting of the preset), result and checkpoint files; how the replicas
// split the cores and stop together. Nothing is simulated.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include "furrow/campaign/sim_runner.hpp"
#include "furrow/campaign/soil_calibration.hpp"
#include "furrow/common/error.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using nlohmann::json;

namespace {
jobs::Job job(std::int64_t id, json overrides = json::object(), std::string tool = "") {
  jobs::Job j;
  j.id = id;
  j.params.depth_setpoint_mm = 260;
  j.params.speed_setpoint_mps = 0.8;
  j.params.preset = "test";
  j.params.tool = std::move(tool);
  j.params.overrides = std::move(overrides);
  return j;
}

std::string error_of(const jobs::Job& j) {
  try {
    campaign::job_preset(j);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SimRunner, TheRequestCarriesTheJobAndItsFiles) {
  campaign::SimRunnerOptions o;
  o.result_dir = "/srv/results";
  o.bed_cache_dir = "/srv/beds";
  o.threads = 3;
  o.checkpoint_every_s = 7;
  const auto req = campaign::make_sim_request(job(42), o);
  EXPECT_DOUBLE_EQ(req.depth_mm, 260);
  EXPECT_DOUBLE_EQ(req.speed_mps, 0.8);
  EXPECT_EQ(req.preset.name, "test");
  EXPECT_EQ(req.out, "/srv/results/job-42.h5");
  EXPECT_EQ(req.checkpoint, "/srv/results/job-42.ckpt.h5");
  EXPECT_TRUE(req.resume_from.empty());
  EXPECT_EQ(req.bed_cache_dir, "/srv/beds");
  EXPECT_EQ(req.threads, 3);
  EXPECT_DOUBLE_EQ(req.checkpoint_every_s, 7);
}

TEST(SimRunner, OverridesArePatchedOntoThePreset) {
  const auto plain = campaign::job_preset(job(1));
  const auto patched = campaign::job_preset(job(1, {{"bed", {{"seed", 7}}}, {"travel_m", 0.25}}));
  EXPECT_EQ(patched.bed.seed, 7u);
  EXPECT_NE(plain.bed.seed, 7u);
  EXPECT_DOUBLE_EQ(patched.travel_m, 0.25);
  EXPECT_NE(plain.bed.hash(), patched.bed.hash()) << "another seed is another bed";
  // Everything not in the patch is the preset's.
  EXPECT_EQ(patched.bed.count, plain.bed.count);
  EXPECT_DOUBLE_EQ(patched.bed.radius_min_m, plain.bed.radius_min_m);
  EXPECT_EQ(patched.tool.to_json(), plain.tool.to_json());
  EXPECT_EQ(patched.name, "test");
  // An empty patch changes nothing.
  EXPECT_EQ(campaign::job_preset(job(1, json::object())).to_json(), plain.to_json());
  EXPECT_EQ(campaign::job_preset(job(1, nullptr)).to_json(), plain.to_json());
}

TEST(SimRunner, AnOverrideThatIsNotASettingIsAnErrorNamingIt) {
  EXPECT_NE(error_of(job(5, {{"bed", {{"sed", 7}}}})).find("job 5: field 'overrides.bed.sed'"), std::string::npos)
      << error_of(job(5, {{"bed", {{"sed", 7}}}}));
  EXPECT_NE(error_of(job(5, {{"travle_m", 1}})).find("'overrides.travle_m'"), std::string::npos);
  EXPECT_NE(error_of(job(5, {{"tool", {{"subsoiler", {{"arc_radius", 0.3}}}}}})).find("overrides.tool.subsoiler.arc_radius"),
            std::string::npos);
  EXPECT_NE(error_of(job(5, json::array({1, 2}))).find("must be an object"), std::string::npos);
  // A known key with a value of the wrong kind is refused by the preset's own reader.
  EXPECT_THROW(campaign::job_preset(job(5, {{"travel_m", "far"}})), std::exception);
}

TEST(SimRunner, AToolThatIsNotThereIsAnError) {
  furrow::testing::TempDir dir;
  EXPECT_NE(error_of(job(3, json::object(), dir.file("nope.stl"))).find("no such file"), std::string::npos);
}

TEST(SimRunner, AnStlToolReplacesThePresetsAndItsSettingsCanBeOverridden) {
  furrow::testing::TempDir dir;
  const std::string stl = dir.file("shank.stl");
  std::ofstream(stl) << "solid t\n"
                        "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 10 0\nvertex 10 0 0\nendloop\nendfacet\n"
                        "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 10 0 0\nvertex 0 0 10\nendloop\nendfacet\n"
                        "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 10\nvertex 0 10 0\nendloop\nendfacet\n"
                        "facet normal 1 1 1\nouter loop\nvertex 10 0 0\nvertex 0 10 0\nvertex 0 0 10\nendloop\nendfacet\n"
                        "endsolid t\n";
  const auto p = campaign::job_preset(job(8, {{"tool", {{"stl_scale", 0.001}, {"stl_yaw_deg", 90}}}}, stl));
  ASSERT_TRUE(p.tool.stl);
  EXPECT_EQ(*p.tool.stl, std::filesystem::path(stl));
  EXPECT_DOUBLE_EQ(p.tool.stl_scale, 0.001);
  EXPECT_DOUBLE_EQ(p.tool.stl_yaw_deg, 90);
  EXPECT_EQ(p.tool.placed_triangles().size(), 4u);
  // The parametric shank's settings are not settings of an STL tool.
  EXPECT_NE(error_of(job(8, {{"tool", {{"subsoiler", {{"arc_radius_m", 0.3}}}}}}, stl)).find("overrides.tool.subsoiler"),
            std::string::npos);
  // A tool JSON is read as the tool.
  const std::string spec = dir.file("tool.json");
  std::ofstream(spec) << json{{"subsoiler", {{"arc_radius_m", 0.31}}}}.dump();
  EXPECT_DOUBLE_EQ(campaign::job_preset(job(9, json::object(), spec)).tool.subsoiler.arc_radius_m, 0.31);
}

// How run_replicas splits the cores (docs/calibration.md, "Replicas"): min(replicas, threads)
// passes at once, threads / that many each; one at a time keeps the request's threads.
TEST(Replicas, ThePlanSplitsTheThreadsBetweenThePassesAtOnce) {
  using campaign::replica_plan;
  auto plan = replica_plan(2, 2);
  EXPECT_EQ(plan.concurrent, 2);
  EXPECT_EQ(plan.threads_each, 1);
  plan = replica_plan(8, 2);
  EXPECT_EQ(plan.concurrent, 2);
  EXPECT_EQ(plan.threads_each, 4);
  plan = replica_plan(2, 4);  // four replicas on two cores: two at a time
  EXPECT_EQ(plan.concurrent, 2);
  EXPECT_EQ(plan.threads_each, 1);
  plan = replica_plan(3, 2);
  EXPECT_EQ(plan.threads_each, 1);
  plan = replica_plan(2, 1);  // one replica: the request's threads
  EXPECT_EQ(plan.concurrent, 1);
  EXPECT_EQ(plan.threads_each, 2);
  plan = replica_plan(1, 2);  // one core: one after another
  EXPECT_EQ(plan.concurrent, 1);
  EXPECT_EQ(plan.threads_each, 1);
  plan = replica_plan(0, 2, {1});  // forced one after another: 0 (every core) as requested
  EXPECT_EQ(plan.concurrent, 1);
  EXPECT_EQ(plan.threads_each, 0);
  plan = replica_plan(0, 64);  // every core, every one busy
  EXPECT_GE(plan.concurrent, 1);
  EXPECT_GE(plan.threads_each, 1);
}

namespace {
// A replica runner that runs no pass: replica 0 fails at once, the others report until they
// are told to stop (ReplicaAbandoned), counting their reports.
struct FailingRunner {
  std::atomic<int> reports{0}, abandoned{0};
  std::atomic<int> inside{0}, most_inside{0};  // base progress callers at once
  simlink::PassSummary operator()(const simlink::SimRequest& r, int k) {
    if (k == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      throw Error("replica 0 broke");
    }
    try {
      for (int i = 0; i < 2000; ++i) {
        r.progress(0.001 * i, "pass");
        ++reports;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    } catch (const campaign::ReplicaAbandoned&) {
      ++abandoned;
      throw;
    }
    return {};
  }
};
}  // namespace

TEST(Replicas, AFailedReplicaStopsTheOneBesideItAndItsErrorIsTheOneRethrown) {
  simlink::SimRequest base;
  base.out = "/nonexistent/r.h5";
  base.threads = 2;
  FailingRunner runner;
  base.progress = [&](double, const std::string&) {
    const int now = ++runner.inside;
    runner.most_inside = std::max(runner.most_inside.load(), now);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    --runner.inside;
  };
  campaign::ReplicaOptions ro;
  ro.concurrent = 2;
  ro.finished = [](const simlink::SimRequest&, int) { return true; };  // no bed to settle: no pass runs
  const auto t0 = std::chrono::steady_clock::now();
  try {
    campaign::run_replicas(base, 2, [&](const simlink::SimRequest& r, int k) { return runner(r, k); }, ro);
    FAIL() << "the failed replica's error was not rethrown";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "replica 0 broke");
  }
  EXPECT_EQ(runner.abandoned, 1) << "the other replica stopped at its next report";
  EXPECT_LT(runner.reports, 1000) << "... long before its end";
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  EXPECT_EQ(runner.most_inside, 1) << "the base progress is called from one thread at a time";
}

namespace {
// A calibrated model of `base` stored in `st` as calibrate_soil stores one.
void store_model(store::RunStore& st, const simlink::SimPreset& base, const std::string& tag, double depth_mm,
                 double strength_pa, double target_n, bool converged = true,
                 simlink::SoilLaw law = simlink::SoilLaw::cemented) {
  store::SoilModel m;
  const auto p = simlink::soil_law_preset(law, base, strength_pa);
  m.preset = p.to_json();
  m.name = p.name + "-" + tag;
  m.base_preset = base.name;
  m.preset_hash = tag;
  m.preset_path = "/nowhere/" + m.name + ".json";
  m.depth_setpoint_mm = depth_mm;
  m.speed_setpoint_mps = 1.0;
  m.target_n = target_n;
  m.strength_pa = strength_pa;
  m.converged = converged;
  m.calibration = json::object();
  store::SoilModels(st.db()).add(m);
}
}  // namespace

TEST(CalibrationStart, TheNearestModelOfTheSameBaseInTheStoreIsWhereTheSearchStarts) {
  furrow::testing::TempDir dir;
  store::RunStore st(dir.file("models.db"));
  const simlink::SimPreset base = simlink::SimPreset::load("test");
  simlink::CalibrationSettings cs;
  auto start = [&](double depth_mm, double target_n) {
    return campaign::calibration_start(store::SoilModels(st.db()).list(), base, depth_mm, target_n, cs,
                                       simlink::SoilLaw::cemented);
  };
  // An empty store: the default.
  EXPECT_EQ(start(220, 4000).strength_pa, 3e5);
  EXPECT_EQ(start(220, 4000).model, "");

  simlink::SimPreset other_bed = base;
  other_bed.bed.seed = 9;
  simlink::SimPreset other_base = base;
  other_base.name = "quick";
  store_model(st, base, "old", 220, 5e5, 4000);
  store_model(st, base, "new", 220, 6e5, 4200);
  store_model(st, base, "notconverged", 220, 9e6, 4000, false);
  store_model(st, other_base, "otherbase", 220, 2e6, 4000);
  store_model(st, other_bed, "otherbed", 220, 3e6, 4000);
  store_model(st, base, "shallow", 180, 1e5, 2800);
  // The same depth: the newest of the two there, scaled along the power law to the new target.
  auto s = start(220, 4600);
  EXPECT_NE(s.model.find("-new"), std::string::npos) << s.model;
  EXPECT_DOUBLE_EQ(s.strength_pa, 6e5 * std::pow(4600.0 / 4200.0, 1 / cs.prior_slope));
  EXPECT_NE(s.why.find("scaled"), std::string::npos) << s.why;
  // Another depth: the nearest model's, carried there by the simulated soil's depth trend, then
  // to the target by the power law.
  const double q = cs.prior_depth_exponent, k = cs.prior_slope;
  s = start(190, 3000);
  EXPECT_NE(s.model.find("-shallow"), std::string::npos) << s.model;
  EXPECT_DOUBLE_EQ(s.strength_pa, 1e5 * std::pow(3000 / (2800 * std::pow(190.0 / 180.0, q)), 1 / k));
  s = start(260, 5400);
  EXPECT_NE(s.model.find("-new"), std::string::npos) << s.model;
  EXPECT_DOUBLE_EQ(s.strength_pa, 6e5 * std::pow(5400 / (4200 * std::pow(260.0 / 220.0, q)), 1 / k));
  // A target that is the model's own draft at the new depth starts at the model's strength.
  EXPECT_DOUBLE_EQ(start(260, 4200 * std::pow(260.0 / 220.0, q)).strength_pa, 6e5);
  // Never outside the search range.
  cs.strength_max_pa = 4e5;
  EXPECT_EQ(start(220, 4600).strength_pa, 4e5);
  cs.strength_max_pa = simlink::CalibrationSettings{}.strength_max_pa;
  // A model of the other soil law is no start: the cohesive search starts from its own default
  // until a cohesive model is stored, and then from that one; the cemented search ignores it.
  const auto cohesive_start = [&](double target_n) {
    return campaign::calibration_start(store::SoilModels(st.db()).list(), base, 220, target_n, cs, simlink::SoilLaw::cohesive);
  };
  EXPECT_EQ(cohesive_start(4200).strength_pa, simlink::kCohesiveFirstPa);
  store_model(st, base, "coh", 220, 1.2e5, 4000, true, simlink::SoilLaw::cohesive);
  EXPECT_NE(cohesive_start(4200).model.find("-coh"), std::string::npos);
  EXPECT_DOUBLE_EQ(cohesive_start(4000).strength_pa, 1.2e5);
  EXPECT_NE(start(220, 4600).model.find("-new"), std::string::npos);
  // Another base preset finds nothing of this one's.
  cs = {};
  simlink::SimPreset paper = base;
  paper.name = "paper";
  EXPECT_EQ(campaign::calibration_start(store::SoilModels(st.db()).list(), paper, 220, 4000, cs, simlink::SoilLaw::cemented)
                .strength_pa,
            3e5);
  // The start is recorded as JSON and read back the same (a resumed job starts there).
  const auto back = campaign::CalibrationStart::from_json(s.to_json());
  EXPECT_EQ(back.strength_pa, s.strength_pa);
  EXPECT_EQ(back.model, s.model);
}
