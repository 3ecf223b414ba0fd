// The soil calibration end to end with the real binary, a real SQLite run store and the real
// DEM (the `test` preset, 0.15 m passes, so each pass takes seconds): `furrow calibrate`
// recovers a strength it was given (the target made by a pass with it), refuses a depth without
// runs and a target out of reach with the errors the docs give; a calibration job killed mid-way
// is resumed by another worker, retraces its trials and completes once, then queues the
// simulation of every depth with the model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/store/soil_tests.hpp"
#include "support/doc_blocks.hpp"
#include "bed_cache.hpp"
#include "support/child_process.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"

using namespace std::chrono_literals;
using furrow::testing::bed_cache;
using furrow::testing::ChildProcess;
using furrow::testing::run_command;
using furrow::testing::slurp;
using nlohmann::json;

namespace {

const std::string F = FURROW_EXE;

// A field run stored as complete with the given steady mean (the calibration reads only that).
std::int64_t field_run(const std::string& db, double depth_mm, double mean_n) {
  furrow::store::RunStore st(db);
  furrow::store::RunInfo info;
  info.name = "field " + std::to_string(int(depth_mm));
  info.source = "test";
  info.depth_setpoint_mm = depth_mm;
  info.speed_setpoint_mps = 1;
  info.layout = info.calibration = info.geometry = json::object();
  const auto id = st.create_run(info);
  std::vector<furrow::decoder::Sample> s(10);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s[i].seq = i;
    s[i].t_s = 0.1 * double(i);
    s[i].draft_n = mean_n;
  }
  st.append_samples(id, s);
  furrow::store::RunSummary sum;
  sum.sample_count = 10;
  sum.duration_s = 1;
  sum.mean_draft_n = mean_n;
  sum.steady_start_s = 0;
  st.finish_run(id, sum);
  return id;
}

// The bundled test preset with its whole 0.5 m pass (the suite's preset dir shortens it to
// 0.15 m, where the tool has barely entered and the draft hardly tells one strength from another).
std::string full_test_preset(const furrow::testing::TempDir& dir) {
  json p = json::parse(std::ifstream(std::string(FURROW_SOURCE_DIR) + "/simlink/presets/test.json"));
  const std::string f = dir.file("test-full.json");
  std::ofstream(f) << p.dump(1);
  return f;
}

// That preset with the cemented bond of strength s (the calibrations here fit the cemented
// soil: --soil-law cemented; the cohesive law's own search is the same code).
std::string cemented_test_preset(const furrow::testing::TempDir& dir, double s) {
  json p = json::parse(std::ifstream(full_test_preset(dir)));
  p["name"] = "test-cemented-known";
  p["bed"]["bond"] = {{"radius_multiplier", 1.0}, {"stiffness_rule", "contact"}, {"normal_strength_pa", s}, {"shear_strength_pa", s}};
  p["rest_before_bonding_s"] = 0.03;
  const std::string f = dir.file("known.json");
  std::ofstream(f) << p.dump(1);
  return f;
}

double simulate(const furrow::testing::TempDir& dir, const std::string& preset, double depth) {
  auto r = run_command(F + " sim --depth-mm " + std::to_string(depth) + " --preset " + preset + " --out " +
                           dir.file("known.h5") + " --bed-cache " + bed_cache() + " --threads 2 --json --no-progress",
                       dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return json::parse(r.out).at("steady_mean_n").get<double>();
}

std::string calibrate_cmd(const std::string& db, double depth, const std::string& more = "", const std::string& preset = "test") {
  return F + " calibrate --db " + db + " --depth-mm " + std::to_string(depth) + " --preset " + preset + " --bed-cache " + bed_cache() +
         " --threads 2 --no-progress --soil-law cemented " + more;
}

}  // namespace

// `furrow sim` says when its mean includes the tool's entry (docs/subsoiler.md, "Stopping when
// the mean is known"): the line is there exactly when the summary's steady window starts
// before engaged_travel_m, the same pass run for its JSON deciding which.
TEST(CalibrationIntegration, SimSaysWhenItsMeanIncludesTheToolsEntry) {
  furrow::testing::TempDir dir;
  const std::string cmd = F + " sim --depth-mm 220 --preset test --bed-cache " + bed_cache() + " --threads 1 --no-progress --out ";
  const auto text = run_command(cmd + dir.file("a.h5"), dir);
  ASSERT_EQ(text.status, 0) << text.err;
  const auto js = run_command(cmd + dir.file("b.h5") + " --json", dir);
  ASSERT_EQ(js.status, 0) << js.err;
  const json s = json::parse(js.out);
  const double engaged = s.at("engaged_travel_m").get<double>();
  EXPECT_GT(engaged, 0.3);  // the default subsoiler's shank meets the surface 0.3-0.4 m behind its tip
  const bool before = s.at("steady_start_s").get<double>() * s.at("speed_mps").get<double>() < engaged;
  const bool said = text.out.find("before the whole tool") != std::string::npos;
  EXPECT_EQ(said, before) << text.out;
}

TEST(CalibrationIntegration, RecoversAKnownStrengthFromATargetMadeByAPassWithIt) {
  furrow::testing::TempDir dir;
  const double s_true = 4e5, depth = 150;
  const double target = simulate(dir, cemented_test_preset(dir, s_true), depth);
  ASSERT_GT(target, 0);
  const std::string db = dir.file("f.db");
  field_run(db, depth, target);
  field_run(db, 110, 0.5 * target);  // another depth: not the target
  auto r = run_command(calibrate_cmd(db, depth, "--json --max-trials 10 --tolerance 0.02", full_test_preset(dir)), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json m = json::parse(r.out);
  EXPECT_TRUE(m.at("converged").get<bool>()) << m.dump(1);
  EXPECT_NEAR(m.at("target_n").get<double>(), target, 1e-9 * target);
  // The search stops within max(2 %, 2 standard errors of the pass's own mean) of the target
  // draft; the draft rises with the strength as about S^1.4 here (840 / 2348 / 5892 N at
  // 2e5 / 4e5 / 8e5 Pa, 150 mm), so a draft within ~5 % puts the strength within ~4 %, plus
  // the pass's jaggedness in the strength: 20 % allowed (a twentieth of the 1e3 .. 1e7 range).
  const double s = m.at("strength_pa").get<double>();
  EXPECT_LT(std::abs(std::log(s / s_true)), std::log(1.2)) << s;
  EXPECT_EQ(m.at("run_ids").size(), 1u);
  // The model is stored, with its preset file, and listed.
  EXPECT_TRUE(std::filesystem::is_regular_file(m.at("preset_path").get<std::string>()));
  auto ls = run_command(F + " soils --db " + db + " --json", dir);
  ASSERT_EQ(ls.status, 0) << ls.err;
  const json list = json::parse(ls.out);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].at("name"), m.at("name"));
  EXPECT_GE(list[0].at("calibration").at("trials").size(), 2u);
}

TEST(CalibrationIntegration, NoRunsAtTheDepthNamesTheDepthsThatHaveThem) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("f.db");
  field_run(db, 180, 2800);
  field_run(db, 260, 5400);
  auto r = run_command(calibrate_cmd(db, 220), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("no complete field runs at 220 mm"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("depths with complete runs: 180 mm, 260 mm"), std::string::npos) << r.err;
}

TEST(CalibrationIntegration, ATargetBelowTheWeakestBondsDraftGivesTheReachableRange) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("f.db");
  field_run(db, 150, 1.0);  // 1 N: less than the cohesionless soil's draft
  // Start near the weak end so the walk down is short.
  auto r = run_command(calibrate_cmd(db, 150, "--first-strength-pa 3e3 --max-trials 6"), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("below the draft of the weakest bond tried"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("reachable in 1e+03 Pa .. 1e+07 Pa: from"), std::string::npos) << r.err;
}

TEST(CalibrationIntegration, AJobKilledMidWayIsResumedAndCompletesOnceThenEveryDepthIsSimulated) {
  furrow::testing::TempDir dir;
  const std::string db = dir.file("q.db"), results = dir.file("results");
  field_run(db, 150, 2000);
  field_run(db, 110, 1200);
  std::int64_t id = 0;
  {
    furrow::store::RunStore st(db);
    furrow::jobs::JobQueue q(st.db());
    furrow::jobs::SimParams p;
    p.kind = furrow::jobs::JobKind::calibration;
    p.depth_setpoint_mm = 150;
    p.speed_setpoint_mps = 1;
    p.preset = "test";
    p.overrides = {{"soil_law", "cemented"}};
    id = q.enqueue(p).first;
  }
  auto job = [&] {
    furrow::sql::Database d(db);
    return *furrow::jobs::JobQueue(d).get(id);
  };
  auto args = [&](const std::string& name, std::vector<std::string> more) {
    std::vector<std::string> a = {"worker", "--db", db, "--result-dir", results, "--bed-cache", bed_cache(), "--name", name,
                                  "--threads", "2", "--progress-every-s", "1"};
    a.insert(a.end(), more.begin(), more.end());
    return a;
  };
  const auto trials_file = std::filesystem::path(results) / ("job-" + std::to_string(id) + ".calibration.json");
  {
    ChildProcess a(F, args("A", {}), dir.file("a.log"));
    // Killed once a trial is done and saved (and the next one is running).
    const auto until = std::chrono::steady_clock::now() + 600s;
    // (The file is there from the start, holding where the search starts; then each trial.)
    auto trials_saved = [&] {
      if (!std::filesystem::exists(trials_file)) return std::size_t(0);
      const json j = json::parse(std::ifstream(trials_file), nullptr, false);
      return j.is_object() && j.contains("trials") ? j.at("trials").size() : std::size_t(0);
    };
    while (std::chrono::steady_clock::now() < until && trials_saved() == 0) std::this_thread::sleep_for(200ms);
    ASSERT_GE(trials_saved(), 1u) << slurp(dir.file("a.log"));
    a.stop(SIGKILL);
  }
  const json saved = json::parse(std::ifstream(trials_file));
  ASSERT_GE(saved.at("trials").size(), 1u);
  ASSERT_EQ(job().state, "running") << "nobody told the queue";
  ChildProcess b(F, args("B", {"--stale-after-s", "3"}), dir.file("b.log"));
  const auto until = std::chrono::steady_clock::now() + 900s;
  while (std::chrono::steady_clock::now() < until && job().state != "done" && job().state != "failed")
    std::this_thread::sleep_for(500ms);
  const auto done = job();
  ASSERT_EQ(done.state, "done") << done.error << slurp(dir.file("b.log"));
  EXPECT_EQ(done.completions, 1);
  EXPECT_EQ(done.attempts, 2);
  const std::string blog = slurp(dir.file("b.log"));
  EXPECT_NE(blog.find("resuming the calibration after " + std::to_string(saved.at("trials").size()) + " trials"),
            std::string::npos) << blog;
  // The trials B retraced are A's, at the same strengths (the first ones of the model's list).
  furrow::store::RunStore st(db);
  const auto models = furrow::store::SoilModels(st.db()).list();
  ASSERT_EQ(models.size(), 1u);
  const auto& trials = models[0].calibration.at("trials");
  ASSERT_GE(trials.size(), saved.at("trials").size());
  for (std::size_t k = 0; k < saved.at("trials").size(); ++k)
    EXPECT_EQ(trials[k].at("strength_pa"), saved.at("trials")[k].at("strength_pa"));
  // It started where A did (saved with A's trials), which is the model's recorded start.
  ASSERT_TRUE(saved.contains("start")) << saved.dump(1);
  EXPECT_EQ(models[0].calibration.at("start").at("strength_pa"), saved.at("start").at("strength_pa"));
  EXPECT_EQ(trials[0].at("strength_pa"), saved.at("start").at("strength_pa"));
  // Both depths with runs are queued with the model, and one triaxial test of it.
  int with_model = 0, soil_tests = 0;
  for (const auto& j : furrow::jobs::JobQueue(st.db()).list()) {
    if (j.params.is_soil_test() && j.params.soil_model == models[0].name) ++soil_tests;
    else if (!j.params.is_calibration() && j.params.soil_model == models[0].name) ++with_model;
  }
  EXPECT_EQ(with_model, 2);
  EXPECT_EQ(soil_tests, 1);
  b.stop(SIGTERM);
}

TEST(SoilTestJob, QueuedFromTheTerminalRunByAWorkerAndRecordedUnderItsSoil) {
  // `furrow soiltest triaxial --enqueue` checks the spec and queues it; `furrow worker --once`
  // runs it with progress, writes the curves and records c and phi in soil_tests.
  furrow::testing::TempDir dir;
  const std::string db = dir.file("q.db"), results = dir.file("results");
  { furrow::store::RunStore st(db); }
  // A bad field is refused before anything is queued, naming it.
  auto bad = run_command(F + " soiltest triaxial --preset test --db " + db + " --enqueue --pressures-kpa 25,-5", dir);
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("confining_kpa"), std::string::npos) << bad.err;
  auto q = run_command(F + " soiltest triaxial --preset test --db " + db +
                           " --enqueue --soil 'bench soil' --spheres 300 --pressures-kpa 25,50 --final-strain 0.03 --curve-points 20",
                       dir);
  ASSERT_EQ(q.status, 0) << q.err;
  EXPECT_NE(q.out.find("queued soil test job"), std::string::npos) << q.out;
  // The documented job example, queued as a script or the HTTP API would queue it.
  {
    furrow::store::RunStore st(db);
    furrow::jobs::SimParams p;
    p.kind = furrow::jobs::JobKind::soil_test;
    p.preset = "test";
    p.overrides = json::parse(furrow::testing::doc_block("docs/soil-tests.md", "soiltest-job-example"));
    furrow::jobs::JobQueue(st.db()).enqueue(p);
  }
  auto w = run_command(F + " worker --db " + db + " --result-dir " + results + " --once --threads 2 --progress-every-s 0", dir);
  ASSERT_EQ(w.status, 0) << w.err;
  furrow::store::RunStore st(db);
  const auto jobs = furrow::jobs::JobQueue(st.db()).list();
  ASSERT_EQ(jobs.size(), 2u);
  for (const auto& j : jobs) {
    EXPECT_EQ(j.state, "done") << j.error;
    EXPECT_EQ(j.completions, 1);
    ASSERT_TRUE(std::filesystem::exists(j.result_path)) << j.result_path;
    // The HDF5 layout docs/soil-tests.md gives: every listed dataset, one length per test.
    furrow::h5::File f(j.result_path, furrow::h5::File::Mode::read_only);
    EXPECT_EQ(f.root().attr_string("format"), "furrow-soiltest-1");
    std::istringstream attrs(furrow::testing::doc_block("docs/soil-tests.md", "soiltest-h5-root-attributes"));
    for (std::string a; std::getline(attrs, a);) EXPECT_TRUE(f.root().has_attr(a)) << a;
    std::istringstream names(furrow::testing::doc_block("docs/soil-tests.md", "soiltest-h5-triaxial"));
    std::string name;
    std::size_t length = 0;
    while (std::getline(names, name)) {
      const auto slash = name.rfind('/');
      const auto n = f.root().open_group(name.substr(0, slash)).dims(name.substr(slash + 1)).at(0);
      if (length == 0) length = n;
      EXPECT_EQ(n, length) << name;
      // Every curve carries its unit: kPa for stresses, "1" for strains and counts.
      const std::string units = f.root().open_group(name.substr(0, slash)).units(name.substr(slash + 1));
      EXPECT_EQ(units, name.find("_kpa") != std::string::npos ? "kPa" : "1") << name;
    }
    EXPECT_GT(length, 5u);
  }
  EXPECT_NE((w.out + w.err).find("soil test (triaxial) of bench soil"), std::string::npos) << w.out << w.err;
  const auto rec = furrow::store::SoilTests(st.db()).newest_for("bench soil");
  ASSERT_TRUE(rec);
  EXPECT_EQ(rec->kind, "triaxial");
  EXPECT_EQ(rec->summary.at("tests").size(), 2u);
  EXPECT_TRUE(rec->summary.at("mohr_coulomb").at("cohesion_kpa").is_number());
  // The record holds the residual envelope too (the post-peak plateau), finite.
  const auto& residual = rec->summary.at("mohr_coulomb_residual");
  ASSERT_TRUE(residual.is_object()) << rec->summary.dump(2);
  EXPECT_TRUE(std::isfinite(residual.at("cohesion_kpa").get<double>()));
  EXPECT_TRUE(std::isfinite(residual.at("friction_angle_deg").get<double>()));
  for (const auto& t : rec->summary.at("tests"))
    EXPECT_LE(t.at("residual_deviator_kpa").get<double>(), t.at("peak_deviator_kpa").get<double>());
  EXPECT_EQ(rec->curves.at("tests")[0].at("deviator_kpa").size(), rec->curves.at("tests")[0].at("axial_strain").size());
  EXPECT_EQ(jobs[0].summary.at("soil_test_id").get<std::int64_t>(), rec->id);
  EXPECT_EQ(jobs[0].summary.at("mohr_coulomb_residual"), residual);  // the job's summary has both fits too
}
