#include "furrow/campaign/soil_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/error.hpp"
#include "furrow/comparison/field_runs.hpp"
#include "furrow/jobs/job_files.hpp"
#include "furrow/common/hash.hpp"
#include "furrow/sim_result/result_check.hpp"

namespace furrow::campaign {
namespace {

std::string mm(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", d);
  return buf;
}
std::string pa(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g Pa", s);
  return buf;
}

}  // namespace

std::vector<double> depths_with_runs(store::RunStore& st) { return comparison::depths_with_runs(st.list_runs()); }

std::optional<double> middle_depth(const std::vector<double>& depths) {
  if (depths.empty()) return std::nullopt;
  return depths[(depths.size() - 1) / 2];
}

FieldTarget field_target(store::RunStore& st, double depth_mm, std::optional<double> speed_mps) {
  const auto f = comparison::field_stats(st.list_runs(), comparison::FieldSelection{depth_mm, speed_mps});
  if (!f) {
    std::string have;
    for (double d : depths_with_runs(st)) have += (have.empty() ? "" : ", ") + mm(d) + " mm";
    throw Error(st.db().path() + ": no complete field runs at " + mm(depth_mm) + " mm" +
                (speed_mps ? " and " + mm(*speed_mps) + " m/s" : "") + " to calibrate against (" +
                (have.empty() ? "no depth has complete runs" : "depths with complete runs: " + have) + ")");
  }
  FieldTarget t;
  t.depth_mm = depth_mm;
  t.mean_n = f->mean;
  t.sd_n = f->sd;
  t.speed_mps = f->speed;
  t.run_ids = f->run_ids;
  return t;
}

std::filesystem::path default_soil_dir(const std::filesystem::path& db) {
  auto p = std::filesystem::absolute(db);
  return p.parent_path() / (p.filename().string() + ".soils");
}

nlohmann::json CalibrationStart::to_json() const { return {{"strength_pa", strength_pa}, {"model", model}, {"why", why}}; }

CalibrationStart CalibrationStart::from_json(const nlohmann::json& j) {
  CalibrationStart s;
  s.strength_pa = j.at("strength_pa").get<double>();
  s.model = j.value("model", "");
  s.why = j.value("why", "");
  return s;
}

namespace {
// A model calibrated on the same base: its base preset's name, its bed (the hash leaves the bond
// out: particles, contact law, seed), the same soil law, converged.
bool same_base(const store::SoilModel& m, const simlink::SimPreset& base, simlink::SoilLaw law) {
  if (m.base_preset != base.name || !m.converged || !(m.strength_pa > 0 && m.target_n > 0 && m.depth_setpoint_mm > 0))
    return false;
  try {
    const simlink::SimPreset p = simlink::SimPreset::from_json(m.preset, "soil model " + m.name, {});
    return simlink::soil_law_of(p) == law && p.bed.hash() == base.bed.hash();
  } catch (const std::exception&) {
    return false;  // a preset this version cannot read is no guide
  }
}
}  // namespace

double default_first_strength(simlink::SoilLaw law, const simlink::CalibrationSettings& cs) {
  return law == simlink::SoilLaw::cohesive ? simlink::kCohesiveFirstPa : cs.first_strength_pa;
}

CalibrationStart calibration_start(const std::vector<store::SoilModel>& models, const simlink::SimPreset& base,
                                   double depth_mm, double target_n, const simlink::CalibrationSettings& cs,
                                   simlink::SoilLaw law) {
  const store::SoilModel* best = nullptr;
  for (const auto& m : models) {
    if (!same_base(m, base, law)) continue;
    const double d = std::abs(m.depth_setpoint_mm - depth_mm);
    if (!best || d < std::abs(best->depth_setpoint_mm - depth_mm) ||
        (d == std::abs(best->depth_setpoint_mm - depth_mm) && m.id > best->id))
      best = &m;
  }
  CalibrationStart s;
  if (!best) {
    s.strength_pa = default_first_strength(law, cs);
    s.why = "no " + std::string(simlink::soil_law_name(law)) + " model of " + base.name + " in the store: the default " +
            pa(s.strength_pa);
    return s;
  }
  s.model = best->name;
  // The model's draft at the new depth with its own strength, had it been simulated there: its
  // target scaled by the simulated soil's depth trend, then the power law to the new target.
  const double at_depth_n = best->target_n * std::pow(depth_mm / best->depth_setpoint_mm, cs.prior_depth_exponent);
  s.strength_pa = best->strength_pa * std::pow(target_n / at_depth_n, 1 / cs.prior_slope);
  s.why = "model " + best->name + " (" + pa(best->strength_pa) + " for " + mm(std::round(best->target_n)) + " N at " +
          mm(best->depth_setpoint_mm) + " mm) scaled to " + mm(std::round(target_n)) + " N at " + mm(depth_mm) + " mm";
  s.strength_pa = std::min(std::max(s.strength_pa, cs.strength_min_pa), cs.strength_max_pa);
  return s;
}

store::SoilModel calibrate_soil(const SoilCalibration& c) {
  store::RunStore st(c.db);
  const FieldTarget target = field_target(st, c.depth_mm, c.speed_mps);
  const simlink::SimPreset base = simlink::SimPreset::load(c.base_preset);
  simlink::CalibrationSettings cs = c.settings;
  cs.target_n = target.mean_n;
  CalibrationStart start;
  if (c.start) {
    start = *c.start;
  } else if (!c.known.empty()) {
    start = {c.known.front().strength_pa, "", "the first trial of the calibration resumed"};
  } else {
    store::SoilModels models(st.db());
    start = calibration_start(models.list(), base, target.depth_mm, target.mean_n, cs, c.law);
  }
  cs.first_strength_pa = start.strength_pa;
  if (c.on_start) c.on_start(start);
  if (c.progress_bar) std::fprintf(stderr, "calibration starts at %.4g Pa: %s\n", start.strength_pa, start.why.c_str());
  const auto dir = c.out_dir.empty() ? default_soil_dir(c.db) : c.out_dir;
  std::filesystem::create_directories(dir);
  const double budget = double(cs.max_trials);
  auto run_trial = [&](double strength, int k) {
    simlink::SimRequest rq;
    rq.depth_mm = target.depth_mm;
    rq.speed_mps = target.speed_mps;
    rq.preset = simlink::soil_law_preset(c.law, base, strength);
    char name[96];
    std::snprintf(name, sizeof name, "calibration-%gmm-trial%d-%.4g.h5", target.depth_mm, k + 1, strength);
    rq.out = dir / name;
    rq.bed_cache_dir = c.bed_cache_dir;
    rq.threads = c.threads;
    rq.progress_bar = c.progress_bar;
    char stage[96];
    std::snprintf(stage, sizeof stage, "trial %d: %.3g Pa", k + 1, strength);
    const std::string stage_name = stage;
    if (c.progress) {
      c.progress(double(k) / budget, stage_name);
      // The bed's stages are worth naming (the first trial may settle a bed for minutes).
      rq.progress = [&c, k, budget, stage_name](double f, const std::string& stage) {
        c.progress((double(k) + f) / budget, stage.rfind("bed:", 0) == 0 ? stage_name + ", " + stage : stage_name);
      };
    }
    if (c.progress_bar) std::fprintf(stderr, "calibration %s (target %.0f N)\n", stage, target.mean_n);
    const ReplicaSet set = run_replicas(rq, c.replicas);
    simlink::StrengthTrial t;
    t.strength_pa = strength;
    for (const auto& p : set.passes) {
      t.replica_means_n.push_back(p.steady_mean_n);
      t.replica_levels_off.push_back(p.levels_off);
      t.replica_sems_n.push_back(p.steady_sem_n);
      t.wall_time_s += p.wall_time_s;
      t.result_files.push_back(p.file);
    }
    t.summarise();
    if (c.progress_bar)
      std::fprintf(stderr, "calibration %s -> %.0f N (sd %.0f N over %d beds)%s; target %.0f N\n", stage, t.mean_n, t.spread_n,
                   c.replicas, t.levels_off() ? "" : ", does not level off", target.mean_n);
    return t;
  };
  const simlink::CalibrationResult r = simlink::calibrate_strength(cs, run_trial, c.known, c.on_trial);

  store::SoilModel m;
  const simlink::SimPreset calibrated = simlink::soil_law_preset(c.law, base, r.strength_pa);
  m.preset = calibrated.to_json();
  m.preset_hash = fnv1a_hex(m.preset.dump());
  m.name = calibrated.name + "-" + m.preset_hash.substr(0, 8);
  m.preset["name"] = m.name;
  m.preset["description"] = calibrated.description + " Calibrated at " + mm(target.depth_mm) + " mm against " +
                            std::to_string(target.run_ids.size()) + " field runs (" + mm(std::round(target.mean_n)) + " N).";
  m.base_preset = base.name;
  m.preset_path = (dir / (m.name + ".json")).string();
  {
    std::ofstream f(m.preset_path);
    f << m.preset.dump(2) << "\n";
    if (!f) throw Error(m.preset_path + ": cannot write the calibrated preset");
  }
  m.depth_setpoint_mm = target.depth_mm;
  m.speed_setpoint_mps = target.speed_mps;
  m.target_n = target.mean_n;
  m.run_ids = target.run_ids;
  m.strength_pa = r.strength_pa;
  m.converged = r.converged;
  m.calibration = r.to_json();
  m.calibration["settings"] = cs.to_json();
  m.calibration["replicas"] = c.replicas;
  m.calibration["soil_law"] = simlink::soil_law_name(c.law);
  m.calibration["start"] = start.to_json();
  m.calibration["field_sd_n"] = target.sd_n;
  store::SoilModels models(st.db());
  if (auto same = models.by_name(m.name)) return *same;  // the same calibration again: the same model
  m.id = models.add(m);
  return m;
}

}  // namespace furrow::campaign
