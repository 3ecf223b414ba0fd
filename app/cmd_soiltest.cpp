// `furrow soiltest triaxial|shear --preset P [--pressures-kpa 25,50,100] [--out T.h5] [--svg
// T.svg] [--db F --soil NAME] [--enqueue] [--json]`: the virtual soil laboratory
// (docs/soil-tests.md), from the terminal or queued for the workers.
#include <cstdio>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "furrow/campaign/soil_lab.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/progress.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::app {

namespace {

struct Args {
  std::string preset = "quick", soil, db, out, svg, bonds = "preset";
  std::vector<double> pressures;
  std::optional<std::int64_t> spheres;
  std::optional<std::uint64_t> seed;
  std::optional<double> strength, friction, inertial, bonding, compaction_friction, final_strain, rate, displacement, height, speed;
  std::optional<int> points;
  int threads = 0;
  bool json = false, no_progress = false, enqueue = false;
};

void add_options(CLI::App* cmd, Args& a, bool triaxial) {
  cmd->add_option("--preset", a.preset, "the soil: quick, paper, test, or a preset JSON (e.g. a calibrated soil model)")
      ->capture_default_str();
  cmd->add_option("--pressures-kpa,--confining-kpa,--normal-kpa", a.pressures,
                  triaxial ? "confining pressures, kPa (comma separated; default 25,50,100)"
                           : "normal stresses, kPa (comma separated; default 25,50,100)")
      ->delimiter(',');
  cmd->add_option("--spheres", a.spheres, "spheres in the specimen (default 5000)");
  cmd->add_option("--seed", a.seed, "seed of the specimen's radii and placement (default 1)");
  cmd->add_option("--bonds", a.bonds, "preset (the preset's bond) or none")->capture_default_str();
  cmd->add_option("--bond-strength-pa", a.strength, "override the bond's normal and shear strength, Pa");
  cmd->add_option("--friction", a.friction, "override the soil-soil friction coefficient");
  cmd->add_option("--inertial-number", a.inertial, "sets the loading rate at the lowest pressure (default 1e-3)");
  cmd->add_option("--bonding-kpa", a.bonding, "stress at which the specimen is compacted and bonded (default 5)");
  cmd->add_option("--compaction-friction", a.compaction_friction, "friction while the specimen is compacted (default 0.2)");
  cmd->add_option("--curve-points", a.points, "points recorded per curve (default 200)");
  if (triaxial) {
    cmd->add_option("--final-strain", a.final_strain, "axial strain at which loading stops (default 0.15)");
    cmd->add_option("--strain-rate", a.rate, "axial strain rate, 1/s (overrides --inertial-number)");
  } else {
    cmd->add_option("--displacement", a.displacement, "shear displacement at which loading stops, over the side (default 0.1)");
    cmd->add_option("--height-over-side", a.height, "the specimen's height over the box side (default 0.6)");
    cmd->add_option("--speed-mps", a.speed, "shear speed, m/s (overrides --inertial-number)");
  }
  cmd->add_option("--soil", a.soil, "the name the result is recorded under (default: the preset's name)");
  cmd->add_option("--db", a.db, "run store: record the result (soil_tests), or queue the test with --enqueue");
  cmd->add_flag("--enqueue", a.enqueue, "queue the test for `furrow worker` / `furrow serve` instead of running it");
  cmd->add_option("--out", a.out, "curves and summary as HDF5 (docs/soil-tests.md)");
  cmd->add_option("--svg", a.svg, "the curves and the envelope as SVG");
  cmd->add_option("--threads", a.threads, "OpenMP threads (default: all cores)");
  cmd->add_flag("--json", a.json, "print the summary as JSON");
  cmd->add_flag("--no-progress", a.no_progress, "no progress bar");
}

campaign::SoilLabRun run_of(const Args& a, const std::string& test) {
  campaign::SoilLabRun r;
  r.test = test;
  r.preset = a.preset;
  r.soil = a.soil;
  auto put = [&](const char* key, const auto& v) {
    if (v) r.spec[key] = *v;
  };
  if (!a.pressures.empty()) r.spec["pressures_kpa"] = a.pressures;
  put("spheres", a.spheres);
  put("seed", a.seed);
  if (a.bonds != "preset") r.spec["bonds"] = a.bonds;
  put("bond_strength_pa", a.strength);
  put("friction", a.friction);
  put("inertial_number", a.inertial);
  put("bonding_kpa", a.bonding);
  put("compaction_friction", a.compaction_friction);
  put("curve_points", a.points);
  put("final_strain", a.final_strain);
  put("strain_rate", a.rate);
  put("displacement", a.displacement);
  put("height_over_side", a.height);
  put("speed_mps", a.speed);
  r.db = a.db;
  r.out_h5 = a.out;
  r.svg = a.svg;
  r.threads = a.threads;
  return r;
}

void run(const Args& a, const std::string& test) {
  campaign::SoilLabRun r = run_of(a, test);
  if (a.enqueue) {
    if (a.db.empty()) throw Error("--enqueue: needs --db (the run store whose queue the workers read)");
    if (!std::filesystem::exists(a.db)) throw Error("--db: " + a.db + ": no such file");
    campaign::check_soil_lab(r);  // a bad field fails here, not in a worker later
    jobs::SimParams p;
    p.kind = jobs::JobKind::soil_test;
    p.preset = std::filesystem::exists(a.preset) ? std::filesystem::absolute(a.preset).string() : a.preset;
    p.soil_model = a.soil;
    p.overrides = {{"test", test}, {"spec", r.spec}};
    store::RunStore st(a.db);
    const auto [id, fresh] = jobs::JobQueue(st.db()).enqueue(p);
    std::printf("%s soil test job %lld (%s)\n", fresh ? "queued" : "already queued:", static_cast<long long>(id), test.c_str());
    return;
  }
  std::optional<ProgressBar> bar;
  if (!a.no_progress) bar.emplace(test + " " + a.preset, 1.0);
  r.progress = [&](double f, const std::string&) {
    if (bar) bar->update(f);
  };
  const campaign::SoilLabOutcome o = campaign::run_soil_lab(r);
  if (bar) bar->finish();
  if (a.json) {
    std::printf("%s\n", o.summary.dump(2).c_str());
    return;
  }
  campaign::print_soil_lab(o.summary);
  if (o.record_id) std::printf("recorded as soil test %lld in %s\n", static_cast<long long>(o.record_id), a.db.c_str());
}

}  // namespace

void register_soiltest(CLI::App& app) {
  auto* top = app.add_subcommand("soiltest", "The virtual soil laboratory: triaxial and direct shear tests of a preset's soil");
  top->require_subcommand(1);
  auto* tri = top->add_subcommand("triaxial", "Triaxial compression at one or more confining pressures; Mohr-Coulomb c and phi");
  auto a = std::make_shared<Args>();
  add_options(tri, *a, true);
  tri->callback([a] { run(*a, "triaxial"); });
  auto* sh = top->add_subcommand("shear", "Direct shear box at one or more normal stresses; Mohr-Coulomb c and phi");
  auto b = std::make_shared<Args>();
  add_options(sh, *b, false);
  sh->callback([b] { run(*b, "shear"); });
}

}  // namespace furrow::app
