#include "furrow/comparison/study_summary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "furrow/analysis/tine_theory.hpp"
#include "furrow/comparison/soil_records.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/sim_result/pass_summary.hpp"
#include "furrow/store/depth_setpoint.hpp"
#include "furrow/store/soil_tests.hpp"

namespace furrow::comparison {

namespace {
// The summary's tine theory: from the newest triaxial record of the soil model the summary's
// simulations ran (the newest of them), else of the preset as printed (that model's base preset;
// without a model, the printed preset of the newest job shown). Null when there is neither
// record, the record has no Mohr-Coulomb fit or no specimen porosity, or the theory refuses its
// c and phi.
std::optional<TineTheory> tine_theory(store::RunStore& st, const StudySummary& sum) {
  // Whose record: the study's soil model, then the preset as printed.
  const store::SoilModel* m = sum.soil_model();
  std::vector<std::string> soils;
  if (m) {
    soils = {m->name, m->base_preset};
  } else {
    const jobs::Job* newest = nullptr;
    for (const auto& e : sum.depths)
      if (e.sim.job && e.sim.soil_model.empty() && (!newest || e.sim.job->id > newest->id)) newest = &*e.sim.job;
    if (newest) soils = {newest->params.preset};
  }
  store::SoilTests tests(st.db());
  std::optional<TriaxialView> lab;
  for (const auto& s : soils)
    if ((lab = newest_triaxial(tests, s))) break;
  if (!lab || !lab->fit || !lab->porosity || !(*lab->porosity >= 0 && *lab->porosity < 1)) return std::nullopt;

  const nlohmann::json preset = m ? m->preset : nlohmann::json::object();
  TineTheory t;
  t.soil = lab->record.soil;
  t.record_id = lab->record.id;
  // A fitted intercept a little below zero (an unbonded soil's scatter) is no cohesion.
  t.cohesion_kpa = std::max(0.0, lab->fit->cohesion_kpa);
  t.friction_angle_deg = lab->fit->friction_angle_deg;
  if (lab->residual_fit) {
    t.residual_cohesion_kpa = lab->residual_fit->cohesion_kpa;
    t.residual_friction_angle_deg = lab->residual_fit->friction_angle_deg;
  }
  t.soil_tool_friction_deg = 2.0 / 3.0 * t.friction_angle_deg;
  t.particle_density_kg_per_m3 = number_at(preset, {"bed", "density_kg_per_m3"}).value_or(2760);
  t.porosity = *lab->porosity;
  t.unit_weight_n_per_m3 = t.particle_density_kg_per_m3 * (1 - t.porosity) * analysis::kTineGravity;
  t.width_m = number_at(preset, {"tool", "subsoiler", "point_width_m"}).value_or(0.06);
  t.rake_deg = number_at(preset, {"tool", "subsoiler", "point_rake_deg"}).value_or(23);
  try {
    for (const auto& e : sum.depths) {
      TineTheory::Depth d;
      d.depth_mm = e.depth_setpoint_mm;
      d.speed_mps = e.field ? e.field->speed : 1.0;
      d.draft_n = t.draft_n(d.depth_mm, d.speed_mps);
      t.depths.push_back(d);
    }
  } catch (const std::invalid_argument&) {
    return std::nullopt;  // c, phi or the tine outside the theory's range (e.g. phi >= 60 deg)
  }
  return t;
}
void fit_trend(DepthTrend& t) {
  std::vector<double> d, f;
  for (const auto& p : t.points) d.push_back(p.depth_mm / 1000), f.push_back(p.draft_n);
  t.fit = analysis::fit_power_law(d, f);
}

DepthTrend field_trend(const StudySummary& sum) {
  DepthTrend t;
  for (const auto& e : sum.depths)
    if (e.field) t.points.push_back({e.depth_setpoint_mm, e.field->mean, 0, std::nullopt});
  fit_trend(t);
  return t;
}

// The soil a pass job ran: its calibrated soil model (the parameters', else its summary's), else
// its printed preset.
std::pair<std::string, bool> soil_of(const jobs::Job& j) {
  if (!j.params.soil_model.empty()) return {j.params.soil_model, true};
  if (const auto s = simlink::PassJobSummary::try_from_json(j.summary); s && !s->soil_model.empty()) return {s->soil_model, true};
  return {j.params.preset, false};
}

// One trend per soil (and tool and overrides) that has a done pass job at a row's depth: its
// newest there. A row's own
// job keeps the figures the row read; another job is read as a row reads its job (sim_of).
std::vector<DepthTrend> simulated_trends(const std::vector<jobs::Job>& all, const StudySummary& sum) {
  struct Soil {
    DepthTrend trend;
    std::int64_t newest = 0;
    std::vector<const jobs::Job*> at;  // per row
  };
  std::vector<Soil> soils;
  for (const auto& j : all) {
    if (j.params.kind != jobs::JobKind::pass || j.state != jobs::JobState::done) continue;
    std::size_t row = 0;
    while (row < sum.depths.size() && !store::same_depth(sum.depths[row].depth_setpoint_mm, j.params.depth_setpoint_mm)) ++row;
    if (row == sum.depths.size()) continue;
    // Not a structured binding: the lambda below captures the name (clang refuses a binding there).
    const std::pair<std::string, bool> soil = soil_of(j);
    const std::string& name = soil.first;
    const bool calibrated = soil.second;
    const nlohmann::json overrides = j.params.overrides.is_object() ? j.params.overrides : nlohmann::json::object();
    auto it = std::find_if(soils.begin(), soils.end(), [&](const Soil& s) {
      return s.trend.soil == name && s.trend.tool == j.params.tool && s.trend.overrides == overrides;
    });
    if (it == soils.end()) {
      soils.push_back({});
      it = soils.end() - 1;
      it->trend.soil = name;
      it->trend.calibrated = calibrated;
      it->trend.tool = j.params.tool;
      it->trend.overrides = overrides;
      it->at.assign(sum.depths.size(), nullptr);
    }
    it->newest = std::max(it->newest, j.id);
    if (!it->at[row] || it->at[row]->id < j.id) it->at[row] = &j;
  }
  std::sort(soils.begin(), soils.end(), [](const Soil& a, const Soil& b) { return a.newest > b.newest; });
  std::vector<DepthTrend> out;
  for (auto& s : soils) {
    for (std::size_t row = 0; row < sum.depths.size(); ++row) {
      const jobs::Job* j = s.at[row];
      if (!j) continue;
      const SimAtDepth* sim = &sum.depths[row].sim;
      std::optional<SimAtDepth> read;
      if (!sim->job || sim->job->id != j->id) sim = &read.emplace(sim_of(*j, false));
      if (sim->mean) s.trend.points.push_back({sum.depths[row].depth_setpoint_mm, *sim->mean, j->id, sim->levels_off});
    }
    fit_trend(s.trend);
    out.push_back(std::move(s.trend));
  }
  return out;
}
}  // namespace

double TineTheory::draft_n(double depth_mm, double speed_mps) const {
  analysis::TineSoil s;
  s.cohesion_pa = 1e3 * cohesion_kpa;
  s.friction_angle_deg = friction_angle_deg;
  s.soil_tool_friction_angle_deg = soil_tool_friction_deg;
  s.unit_weight_n_per_m3 = unit_weight_n_per_m3;
  analysis::Tine t;
  t.width_m = width_m;
  t.rake_deg = rake_deg;
  t.depth_m = depth_mm / 1000;
  t.speed_mps = speed_mps;
  return analysis::godwin_spoor_draft(s, t).draft_n;
}

std::optional<double> signed_error_pct(double field_mean, double simulated_mean) {
  if (field_mean == 0 || !std::isfinite(field_mean) || !std::isfinite(simulated_mean)) return std::nullopt;
  return 100.0 * (simulated_mean - field_mean) / field_mean;
}

StudySummary study_summary(store::RunStore& st, const analysis::AsabeD497& asabe) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  const auto all_jobs = q.list();
  const auto models = store::SoilModels(st.db()).list();
  StudySummary sum;
  sum.asabe = asabe;
  for (double d : study_depths(runs, all_jobs)) {
    StudySummary::Row e;
    e.depth_setpoint_mm = d;
    e.field = field_stats(runs, d);
    e.sim = sim_at(q, d, false);
    e.speed_mps = e.field ? e.field->speed : e.sim.job ? e.sim.job->params.speed_setpoint_mps : 1.0;
    if (e.field && e.sim.mean) {
      e.signed_error_pct = signed_error_pct(e.field->mean, *e.sim.mean);
      if (e.signed_error_pct) e.relative_error_pct = std::abs(*e.signed_error_pct);
    }
    e.asabe_n = asabe.draft_n(d, e.speed_mps);
    e.asabe_low_n = asabe.low_n(d, e.speed_mps);
    e.asabe_high_n = asabe.high_n(d, e.speed_mps);
    const store::SoilModel* m = find_model(models, e.sim.soil_model);
    e.role = sim_role(e.sim, d, m);
    if (m && !sum.model_named(m->name)) sum.soil_models.push_back(*m);
    sum.depths.push_back(std::move(e));
  }
  // Oldest first, so the last is the newest (the store's ids grow).
  std::sort(sum.soil_models.begin(), sum.soil_models.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  // Last: it takes the study's soil model (the newest) and one entry per row.
  sum.tine = tine_theory(st, sum);
  sum.field_trend = field_trend(sum);
  sum.sim_trends = simulated_trends(all_jobs, sum);
  return sum;
}

}  // namespace furrow::comparison
