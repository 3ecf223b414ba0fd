// The comparison's formats for the API (docs/api.md): the study summary as JSON and CSV, the
// tine theory's block, a sweep's grid as JSON and CSV. The model is furrow_comparison's.
#include <cmath>
#include <cstdio>
#include <string>

#include "furrow/analysis/tine_theory.hpp"
#include "furrow/web/report_text.hpp"
#include "report_model.hpp"

namespace furrow::web {

namespace {
nlohmann::json opt_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
std::string json_string(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_string()) return j[key].get<std::string>();
  return {};
}
}  // namespace

nlohmann::json tine_json(const TineTheory& t) {
  const auto& depths = t.depths;
  nlohmann::json d = nlohmann::json::array();
  for (const auto& e : depths) d.push_back({{"depth_mm", e.depth_mm}, {"speed_mps", e.speed_mps}, {"draft_n", e.draft_n}});
  return {{"model", analysis::to_string(analysis::TineModel::godwin_spoor)},
          {"soil", t.soil},
          {"cohesion_kpa", t.cohesion_kpa},
          {"friction_angle_deg", t.friction_angle_deg},
          {"residual_cohesion_kpa", opt_json(t.residual_cohesion_kpa)},
          {"residual_friction_angle_deg", opt_json(t.residual_friction_angle_deg)},
          {"soil_tool_friction_deg", t.soil_tool_friction_deg},
          {"unit_weight_n_per_m3", t.unit_weight_n_per_m3},
          {"width_m", t.width_m},
          {"rake_deg", t.rake_deg},
          {"depths", d}};
}

namespace {
// A depth trend: n, a (N at d = 1 m), the depths fitted, n's standard error, and the points;
// the fit's figures null with fewer than two depths. A simulated soil's names it and its jobs.
nlohmann::json trend_json(const DepthTrend& t, bool simulated) {
  const auto& f = t.fit;
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : t.points) {
    nlohmann::json j = {{"depth_mm", p.depth_mm}, {"draft_n", p.draft_n}};
    if (simulated) {
      j["job_id"] = p.job_id;
      j["levels_off"] = p.levels_off ? nlohmann::json(*p.levels_off) : nlohmann::json(nullptr);
    }
    pts.push_back(j);
  }
  nlohmann::json j;
  if (simulated)
    j = {{"soil", t.soil}, {"calibrated", t.calibrated}, {"tool", t.tool.empty() ? nlohmann::json(nullptr) : nlohmann::json(t.tool)},
         {"overrides", t.overrides}};
  j["exponent"] = f ? nlohmann::json(f->exponent) : nlohmann::json(nullptr);
  j["coefficient_n"] = f ? nlohmann::json(f->coefficient) : nlohmann::json(nullptr);
  j["depths"] = f ? f->points : t.points.size();
  j["exponent_se"] = f ? opt_json(f->exponent_se) : nlohmann::json(nullptr);
  j["points"] = pts;
  return j;
}
}  // namespace

nlohmann::json summary_json(const StudySummary& sum) {
  const auto& depths = sum.depths;
  const auto& tine = sum.tine;
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < depths.size(); ++i) {
    const auto& e = depths[i];
    nlohmann::json j;
    j["depth_setpoint_mm"] = e.depth_setpoint_mm;
    j["speed_mps"] = e.speed_mps;
    const auto& f = e.field;
    j["field"] = f ? nlohmann::json{{"runs", f->runs}, {"mean_draft_n", f->mean}, {"stddev_n", f->sd}, {"min_n", f->min},
                                    {"max_n", f->max}, {"peak_to_peak_n", f->p2p}}
                   : nlohmann::json(nullptr);
    const auto& s = e.sim;
    if (s.job) {
      j["simulation"] = {{"job_id", s.job->id}, {"state", jobs::job_state_name(s.job->state)}, {"preset", s.job->params.preset},
                         {"percent", 100.0 * s.job->progress}, {"mean_draft_n", opt_json(s.mean)},
                         {"steady_start_s", opt_json(s.steady_start)}, {"peak_to_peak_n", opt_json(s.p2p)},
                         {"levels_off", s.levels_off ? nlohmann::json(*s.levels_off) : nlohmann::json(nullptr)},
                         {"steady_trend_n", opt_json(s.trend_n)}, {"steady_trend_share", opt_json(s.trend_share)},
                         {"error", s.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.error)}};
      nlohmann::json means = nlohmann::json::array();
      for (const auto& r : s.replicas) means.push_back(r.mean_n);
      if (s.replicas.empty() && s.mean) means.push_back(*s.mean);
      j["simulation"]["replicas"] = s.replica_count();
      j["simulation"]["replica_means_n"] = means;
      j["simulation"]["spread_n"] = opt_json(s.spread_n);
      j["simulation"]["soil_model"] = s.soil_model.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.soil_model);
      const store::SoilModel* used = sum.model_named(s.soil_model);
      j["simulation"]["soil_model_label"] = used ? nlohmann::json(soil_model_label(*used)) : nlohmann::json(nullptr);
    } else {
      j["simulation"] = nullptr;
    }
    j["role"] = e.role == SimRole::none ? nlohmann::json(nullptr) : nlohmann::json(sim_role_name(e.role));
    j["relative_error_pct"] = opt_json(e.relative_error_pct);
    j["signed_error_pct"] = opt_json(e.signed_error_pct);
    j["asabe_d497"] = {{"draft_n", e.asabe_n}, {"low_n", e.asabe_low_n}, {"high_n", e.asabe_high_n}};
    j["tine_draft_n"] = tine && i < tine->depths.size() ? nlohmann::json(tine->depths[i].draft_n) : nlohmann::json(nullptr);
    rows.push_back(j);
  }
  nlohmann::json model = nullptr;
  if (const auto* m = sum.soil_model()) {
    nlohmann::json trials = nlohmann::json::array();
    for (const auto& t : soil_trials(*m))
      trials.push_back({{"strength_pa", t.strength_pa}, {"mean_n", t.mean_n}, {"sem_n", t.sem_n}, {"levels_off", t.levels_off()}});
    model = {{"name", m->name},
             {"label", soil_model_label(*m)},
             {"base_preset", m->base_preset},
             {"strength_pa", m->strength_pa},
             {"training_depth_mm", m->depth_setpoint_mm},
             {"target_n", m->target_n},
             {"converged", m->converged},
             {"stop_reason", json_string(m->calibration, "stop_reason")},
             {"trials", trials}};
  }
  nlohmann::json sims = nlohmann::json::array();
  for (const auto& t : sum.sim_trends) sims.push_back(trend_json(t, true));
  return {{"asabe_d497", sum.asabe.to_json()},
          {"soil_model", model},
          {"tine_theory", tine ? tine_json(*tine) : nlohmann::json(nullptr)},
          {"depth_trend", {{"field", trend_json(sum.field_trend, false)}, {"simulations", sims}}},
          {"depths", rows}};
}

namespace {
// RFC 4180: a field holding a comma, quote or line break is quoted, its quotes doubled.
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string o = "\"";
  for (char c : v) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}
// A number, or an empty cell.
std::string cell(const std::optional<double>& v, int dec) { return v ? fmt(*v, dec) : std::string(); }
}  // namespace

std::string summary_csv(const StudySummary& sum) {
  const auto& depths = sum.depths;
  const auto& tine = sum.tine;
  std::string o =
      "depth_mm,speed_mps,field_runs,field_mean_n,field_stddev_n,field_min_n,field_max_n,field_peak_to_peak_n,"
      "sim_job,sim_state,sim_preset,sim_mean_n,sim_peak_to_peak_n,relative_error_pct,asabe_n,asabe_low_n,asabe_high_n,sim_levels_off,"
      // Columns added later go at the end, so a reader of the older columns keeps its places.
      "sim_replicas,sim_spread_n,soil_model,role,tine_draft_n,signed_error_pct,soil_model_label\n";
  for (std::size_t i = 0; i < depths.size(); ++i) {
    const auto& e = depths[i];
    const auto& f = e.field;
    const auto& s = e.sim;
    o += fmt(e.depth_setpoint_mm, 1) + "," + fmt(e.speed_mps, 3) + ",";
    o += (f ? std::to_string(f->runs) : "") + ",";
    for (const double* v : {f ? &f->mean : nullptr, f ? &f->sd : nullptr, f ? &f->min : nullptr, f ? &f->max : nullptr,
                            f ? &f->p2p : nullptr})
      o += (v ? fmt(*v, 1) : std::string()) + ",";
    o += (s.job ? std::to_string(s.job->id) : "") + ",";
    o += (s.job ? std::string(jobs::job_state_name(s.job->state)) : "") + ",";
    o += (s.job ? csv_field(s.job->params.preset) : "") + ",";
    o += (s.job ? cell(s.mean, 1) : "") + "," + (s.job ? cell(s.p2p, 1) : "") + ",";
    o += cell(e.relative_error_pct, 2) + ",";
    o += fmt(e.asabe_n, 1) + "," + fmt(e.asabe_low_n, 1) + "," + fmt(e.asabe_high_n, 1) + ",";
    o += std::string(!s.job || !s.levels_off ? "" : *s.levels_off ? "1" : "0") + ",";
    o += (s.job ? std::to_string(s.replica_count()) : "") + "," + cell(s.spread_n, 1) + ",";
    o += csv_field(s.soil_model) + "," + csv_field(sim_role_name(e.role)) + ",";
    o += (tine && i < tine->depths.size() ? fmt(tine->depths[i].draft_n, 1) : std::string()) + ",";
    const store::SoilModel* used = sum.model_named(s.soil_model);
    o += cell(e.signed_error_pct, 2) + "," + (used ? csv_field(soil_model_label(*used)) : std::string()) + "\n";
  }
  return o;
}

nlohmann::json sweep_json(const comparison::SweepGrid& g) {
  const auto& points = g.points;
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : points)
    pts.push_back({{"depth_mm", p.depth_mm},
                   {"speed_mps", p.speed_mps},
                   {"job_id", p.job ? nlohmann::json(p.job->id) : nlohmann::json(nullptr)},
                   {"state", p.job ? nlohmann::json(jobs::job_state_name(p.job->state)) : nlohmann::json(nullptr)},
                   {"percent", p.job ? 100.0 * p.job->progress : 0.0},
                   {"sim_mean_n", opt_json(p.sim_mean_n)},
                   {"field_runs", p.field_runs},
                   {"field_mean_n", opt_json(p.field_mean_n)},
                   {"field_sd_n", opt_json(p.field_sd_n)},
                   {"asabe_n", p.asabe_n},
                   {"asabe_low_n", p.asabe_low_n},
                   {"asabe_high_n", p.asabe_high_n}});
  return {{"sweep", g.sweep}, {"done", g.done}, {"points", pts}};
}

std::string sweep_csv(const comparison::SweepGrid& g) {
  const auto& points = g.points;
  std::string out = "depth_mm,speed_mps,job_id,state,percent,sim_mean_n,field_runs,field_mean_n,field_sd_n,asabe_n,asabe_low_n,asabe_high_n\n";
  auto num = [](const std::optional<double>& v, const char* f = "%.1f") {
    if (!v) return std::string();
    char b[48];
    std::snprintf(b, sizeof b, f, *v);
    return std::string(b);
  };
  for (const auto& p : points) {
    out += num(p.depth_mm, "%g") + "," + num(p.speed_mps, "%g") + "," + (p.job ? std::to_string(p.job->id) : "") + "," +
           (p.job ? jobs::job_state_name(p.job->state) : "") + "," + num(p.job ? 100.0 * p.job->progress : 0.0) + "," +
           num(p.sim_mean_n) + "," + std::to_string(p.field_runs) + "," + num(p.field_mean_n) + "," + num(p.field_sd_n) + "," +
           num(p.asabe_n) + "," + num(p.asabe_low_n) + "," + num(p.asabe_high_n) + "\n";
  }
  return out;
}

}  // namespace furrow::web
