// The report's model: what the pages show, built from the store once per request (the study
// summary, the depth view), and the parameters the pages take. The views in report.cpp render
// only from these.
#include "report_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/analysis/tine_theory.hpp"
#include "furrow/common/error.hpp"
#include "furrow/jobs/job_queue.hpp"

namespace furrow::web {

// ---- parameters ------------------------------------------------------------------------------

namespace {
double query_number(const std::map<std::string, std::string>& q, const std::string& key, double def, double lo,
                    double hi) {
  const auto it = q.find(key);
  if (it == q.end()) return def;
  const std::string& s = it->second;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    throw HttpError(400, "query parameter '" + key + "': '" + s + "' is not a number");
  if (v < lo || v > hi)
    throw HttpError(400, "query parameter '" + key + "': " + s + " is outside [" + fmt(lo, 2) + ", " + fmt(hi, 2) + "]");
  return v;
}
}  // namespace

AsabeParams asabe_from_query(const std::map<std::string, std::string>& q) {
  AsabeParams p;
  if (auto it = q.find("texture"); it != q.end()) {
    if (it->second != "fine" && it->second != "medium" && it->second != "coarse")
      throw HttpError(400, "query parameter 'texture': '" + it->second + "' is not fine, medium or coarse");
    p.texture = it->second;
  }
  p.a = query_number(q, "a", p.a, -1e6, 1e6);
  p.b = query_number(q, "b", p.b, -1e6, 1e6);
  p.c = query_number(q, "c", p.c, -1e6, 1e6);
  // An empty f_i (the summary page's form left blank) means the texture's factor.
  if (auto it = q.find("f_i"); it != q.end() && !it->second.empty()) p.f_i = query_number(q, "f_i", 1.0, 0.01, 10);
  p.range_pct = query_number(q, "range_pct", p.range_pct, 0, 100);
  const double w = query_number(q, "tools", p.tools, 1, 100);
  if (w != std::floor(w)) throw HttpError(400, "query parameter 'tools': '" + q.at("tools") + "' is not a whole number");
  p.tools = static_cast<int>(w);
  return p;
}

XAxis parse_axis(const std::string& s) {
  if (s == "time") return XAxis::time;
  if (s == "distance") return XAxis::distance;
  throw HttpError(400, "query parameter 'axis': '" + s + "' is not time or distance");
}

double parse_depth_mm(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double d = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !(d > 0 && d < 2000))
    throw HttpError(400, what + ": '" + s + "' is not a depth in mm");
  return d;
}

// ---- the data behind the pages ---------------------------------------------------------------


const char* const kRunColours[8] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"};
const char* const kSimColour = "#d62728";
const char* const kRisingSimColour = "#ff9896";
const char* const kAverageColour = "#111111";
const char* const kReplicaColour = "#e6a3a3";
const char* const kSoilColour = "#7b3294";
const char* const kTineColour = "#ff7f0e";

bool same_depth(double a, double b) { return std::abs(a - b) < kSameDepthMm; }

// The depth set-points that have runs or jobs, ascending; values within 0.5 mm are one.
std::vector<double> study_depths(const std::vector<store::RunRow>& runs, const std::vector<jobs::Job>& jobs) {
  std::vector<double> all;
  for (const auto& r : runs) all.push_back(r.info.depth_setpoint_mm);
  for (const auto& j : jobs)
    if (!j.params.is_soil_test()) all.push_back(j.params.depth_setpoint_mm);  // a soil test has no depth
  std::sort(all.begin(), all.end());
  std::vector<double> out;
  for (double d : all)
    if (out.empty() || !same_depth(out.back(), d)) out.push_back(d);
  return out;
}


std::optional<FieldStats> field_stats(const std::vector<store::RunRow>& runs, double depth) {
  FieldStats f;
  std::vector<double> means, p2p;
  double speed = 0;
  for (const auto& r : runs) {
    if (!same_depth(r.info.depth_setpoint_mm, depth) || r.state != store::RunState::complete || !r.summary.mean_draft_n) continue;
    means.push_back(*r.summary.mean_draft_n);
    if (r.summary.draft_peak_to_peak_n) p2p.push_back(*r.summary.draft_peak_to_peak_n);
    speed += r.info.speed_setpoint_mps;
  }
  if (means.empty()) return std::nullopt;
  f.runs = static_cast<int>(means.size());
  const auto ms = analysis::mean_and_sd(means);
  f.mean = ms.mean;
  f.sd = ms.sd;
  f.min = *std::min_element(means.begin(), means.end());
  f.max = *std::max_element(means.begin(), means.end());
  double ps = 0;
  for (double v : p2p) ps += v;
  f.p2p = p2p.empty() ? 0.0 : ps / double(p2p.size());
  f.speed = speed / double(means.size());
  return f;
}


namespace {
std::optional<double> json_number(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}
std::optional<bool> json_bool(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_boolean()) return j[key].get<bool>();
  return std::nullopt;
}
std::string json_string(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_string()) return j[key].get<std::string>();
  return {};
}

// A done job of several replicas (campaign/src/sim_runner.cpp writes the summary): each replica's mean,
// whether it levels off and its file, then their mean, spread and levels_off in place of the
// first replica's. The field is compared with the mean of the beds, not with one bed.
void take_replicas(SimAtDepth& s) {
  const auto& j = s.job->summary;
  if (!j.is_object() || !j.contains("replicas") || !j["replicas"].is_array()) return;
  for (const auto& r : j["replicas"]) {
    const auto m = json_number(r, "steady_mean_n");
    if (!m) continue;
    SimAtDepth::Replica k;
    k.mean_n = *m;
    k.levels_off = json_bool(r, "levels_off").value_or(false);
    k.file = json_string(r, "file");
    s.replicas.push_back(std::move(k));
  }
  if (s.replicas.size() < 2) {
    s.replicas.clear();  // one pass: the job's own figures are its replica's
    return;
  }
  // The first replica is the job's result file (a replica read back on a resume carries no
  // `file` of its own).
  if (s.replicas.front().file.empty()) s.replicas.front().file = s.job->result_path;
  std::vector<double> means;
  bool all_level = true;
  for (const auto& r : s.replicas) means.push_back(r.mean_n), all_level = all_level && r.levels_off;
  const auto ms = analysis::mean_and_sd(means);
  s.mean = json_number(j, "replica_mean_n").value_or(ms.mean);
  s.spread_n = json_number(j, "replica_spread_n").value_or(ms.sd);
  s.levels_off = json_bool(j, "replica_levels_off").value_or(all_level);
}
}  // namespace

SimAtDepth sim_at(jobs::JobQueue& q, double depth, bool curve) {
  SimAtDepth s;
  s.job = q.for_depth(depth);
  if (!s.job) return s;
  s.soil_model = s.job->params.soil_model;
  if (s.job->state != jobs::JobState::done) return s;
  if (s.soil_model.empty()) s.soil_model = json_string(s.job->summary, "soil_model");
  if (!s.job->result_path.empty()) {
    try {
      s.result = read_sim_curve(s.job->result_path, curve);
      s.mean = s.result->steady_mean_n;
      s.p2p = s.result->peak_to_peak_n;
      s.steady_start = s.result->steady_start_s;
      s.levels_off = s.result->levels_off;
      s.trend_n = s.result->steady_trend_n;
      s.trend_share = s.result->steady_trend_share;
      take_replicas(s);
      return s;
    } catch (const std::exception& e) {
      s.error = e.what();
    }
  } else {
    s.error = "the job has no result file";
  }
  // The job's summary has the same figures when the file is gone.
  s.mean = json_number(s.job->summary, "steady_mean_n");
  s.p2p = json_number(s.job->summary, "peak_to_peak_n");
  s.steady_start = json_number(s.job->summary, "steady_start_s");
  s.trend_n = json_number(s.job->summary, "steady_trend_n");
  s.trend_share = json_number(s.job->summary, "steady_trend_share");
  s.levels_off = json_bool(s.job->summary, "levels_off");
  take_replicas(s);
  return s;
}

const char* sim_role_name(SimRole r) {
  switch (r) {
    case SimRole::as_printed: return "as printed";
    case SimRole::training: return "training";
    case SimRole::held_out: return "held-out";
    case SimRole::none: break;
  }
  return "";
}

SimRole sim_role(const SimAtDepth& s, double depth, const store::SoilModel* model) {
  if (!s.job) return SimRole::none;
  if (s.soil_model.empty()) return SimRole::as_printed;
  if (!model) return SimRole::none;  // its model is gone from the store: where it was trained is not known
  return same_depth(model->depth_setpoint_mm, depth) ? SimRole::training : SimRole::held_out;
}

const store::SoilModel* find_model(const std::vector<store::SoilModel>& models, const std::string& name) {
  if (name.empty()) return nullptr;
  for (const auto& m : models)
    if (m.name == name) return &m;
  return nullptr;
}

const store::SoilModel* StudySummary::model_named(const std::string& name) const { return find_model(soil_models, name); }

std::vector<SoilTrial> soil_trials(const store::SoilModel& m) {
  std::vector<SoilTrial> out;
  if (!m.calibration.is_object() || !m.calibration.contains("trials") || !m.calibration["trials"].is_array()) return out;
  for (const auto& t : m.calibration["trials"]) {
    const auto strength = json_number(t, "strength_pa"), mean = json_number(t, "mean_n");
    if (!strength || !mean) continue;
    SoilTrial r;
    r.strength_pa = *strength;
    r.mean_n = *mean;
    r.sem_n = json_number(t, "sem_n");
    r.spread_n = json_number(t, "spread_n");
    r.wall_time_s = json_number(t, "wall_time_s");
    r.levels_off = json_bool(t, "levels_off");
    if (t.contains("replica_means_n") && t["replica_means_n"].is_array())
      r.replicas = static_cast<int>(t["replica_means_n"].size());
    out.push_back(r);
  }
  return out;
}

namespace {
nlohmann::json opt_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
// The summary's tine theory (defined with the soil laboratory, below): from the newest triaxial
// record of the soil model the summary's simulations ran (the newest of them), else of the preset
// as printed (that model's base preset; without a model, the printed preset of the newest job
// shown). Null when there is neither record, the record has no Mohr-Coulomb fit or no specimen
// porosity, or the theory refuses its c and phi.
std::optional<TineTheory> tine_theory(store::RunStore& st, const StudySummary& sum);
}  // namespace


StudySummary study_summary(store::RunStore& st, const AsabeParams& asabe) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  const auto models = store::SoilModels(st.db()).list();
  StudySummary sum;
  sum.asabe = asabe;
  for (double d : study_depths(runs, q.list())) {
    StudySummary::Row e;
    e.depth_setpoint_mm = d;
    e.field = field_stats(runs, d);
    e.sim = sim_at(q, d, false);
    e.speed_mps = e.field ? e.field->speed : e.sim.job ? e.sim.job->params.speed_setpoint_mps : 1.0;
    if (e.field && e.sim.mean && e.field->mean != 0)
      e.relative_error_pct = 100.0 * std::abs(e.field->mean - *e.sim.mean) / e.field->mean;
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
  return sum;
}

nlohmann::json StudySummary::to_json() const {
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
    } else {
      j["simulation"] = nullptr;
    }
    j["role"] = e.role == SimRole::none ? nlohmann::json(nullptr) : nlohmann::json(sim_role_name(e.role));
    j["relative_error_pct"] = opt_json(e.relative_error_pct);
    j["asabe_d497"] = {{"draft_n", e.asabe_n}, {"low_n", e.asabe_low_n}, {"high_n", e.asabe_high_n}};
    j["tine_draft_n"] = tine && i < tine->depths.size() ? nlohmann::json(tine->depths[i].draft_n) : nlohmann::json(nullptr);
    rows.push_back(j);
  }
  nlohmann::json model = nullptr;
  if (const auto* m = soil_model()) {
    nlohmann::json trials = nlohmann::json::array();
    for (const auto& t : soil_trials(*m))
      trials.push_back({{"strength_pa", t.strength_pa}, {"mean_n", t.mean_n}, {"sem_n", opt_json(t.sem_n)},
                        {"levels_off", t.levels_off ? nlohmann::json(*t.levels_off) : nlohmann::json(nullptr)}});
    model = {{"name", m->name},
             {"base_preset", m->base_preset},
             {"strength_pa", m->strength_pa},
             {"training_depth_mm", m->depth_setpoint_mm},
             {"target_n", m->target_n},
             {"converged", m->converged},
             {"stop_reason", json_string(m->calibration, "stop_reason")},
             {"trials", trials}};
  }
  return {{"asabe_d497", asabe.to_json()},
          {"soil_model", model},
          {"tine_theory", tine ? tine->to_json() : nlohmann::json(nullptr)},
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

std::string StudySummary::to_csv() const {
  std::string o =
      "depth_mm,speed_mps,field_runs,field_mean_n,field_stddev_n,field_min_n,field_max_n,field_peak_to_peak_n,"
      "sim_job,sim_state,sim_preset,sim_mean_n,sim_peak_to_peak_n,relative_error_pct,asabe_n,asabe_low_n,asabe_high_n,sim_levels_off,"
      // Columns added later go at the end, so a reader of the older columns keeps its places.
      "sim_replicas,sim_spread_n,soil_model,role,tine_draft_n\n";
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
    o += (tine && i < tine->depths.size() ? fmt(tine->depths[i].draft_n, 1) : std::string()) + "\n";
  }
  return o;
}

std::string depth_label(double d) { return fmt(d, std::abs(d - std::round(d)) < 1e-9 ? 0 : 1); }

// ---- the depth view --------------------------------------------------------------------------



// The straight-line trend's share of a window's variance, over the samples with t in
// [t0, t1]; empty with fewer than 3 of them.
std::optional<double> window_trend_share(const std::vector<double>& t, const std::vector<double>& y, double t0,
                                         double t1) {
  const auto w = analysis::window_stats_in_time(t, y, t0, t1);
  if (w.count < 3) return std::nullopt;
  return w.trend_share;
}

namespace {
// The tool's entry: the first sample reaching 10 % of the steady mean.
double entry_time(const std::vector<double>& t, const std::vector<double>& y, double mean) {
  if (t.empty()) return 0;
  if (mean > 0)
    for (std::size_t i = 0; i < t.size(); ++i)
      if (y[i] >= 0.1 * mean) return t[i];
  return t.front();
}
}  // namespace

std::size_t count_in(const std::vector<double>& t, double a, double b) {
  return static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), b) - std::lower_bound(t.begin(), t.end(), a));
}

// The pointwise mean of the curves on a common grid over the x range they all cover.
void average_curve(const std::vector<std::vector<double>>& xs, const std::vector<const std::vector<double>*>& ys,
                   std::vector<double>& gx, std::vector<double>& gy) {
  double lo = -INFINITY, hi = INFINITY;
  std::size_t n = SIZE_MAX;
  for (const auto& x : xs) {
    if (x.size() < 2) return;
    lo = std::max(lo, x.front());
    hi = std::min(hi, x.back());
    n = std::min(n, x.size());
  }
  if (!(hi > lo) || n < 2) return;
  const std::size_t m = n;
  gx.resize(m);
  gy.assign(m, 0.0);
  for (std::size_t k = 0; k < m; ++k) gx[k] = lo + (hi - lo) * double(k) / double(m - 1);
  for (std::size_t c = 0; c < xs.size(); ++c) {
    const auto& x = xs[c];
    const auto& y = *ys[c];
    std::size_t i = 0;
    for (std::size_t k = 0; k < m; ++k) {
      while (i + 2 < x.size() && x[i + 1] < gx[k]) ++i;
      const double dx = x[i + 1] - x[i];
      const double f = dx > 0 ? std::clamp((gx[k] - x[i]) / dx, 0.0, 1.0) : 0.0;
      gy[k] += y[i] + f * (y[i + 1] - y[i]);
    }
  }
  for (auto& v : gy) v /= double(xs.size());
}



namespace {
// A simulated pass's curve from its result file, its window from MSER-5 to the end.
Curve sim_curve(const SimCurve& res, std::string label, std::string colour, XAxis axis) {
  Curve c;
  c.colour = std::move(colour);
  c.label = std::move(label);
  c.t = res.time_s;
  c.y = res.draft_n;
  c.mean = res.steady_mean_n;
  c.entry = entry_time(c.t, c.y, c.mean);
  c.scale = axis == XAxis::distance && res.speed_mps > 0 ? res.speed_mps : 1.0;
  c.win_start = res.steady_start_s;
  c.win_end = c.t.back();
  c.win_samples = count_in(c.t, c.win_start, c.win_end);
  c.sd = res.steady_std_n;
  c.p2p = res.peak_to_peak_n;
  c.trend_share = res.steady_trend_share;
  return c;
}
}  // namespace

DepthView load_depth(store::RunStore& st, double depth, XAxis axis) {
  DepthView v;
  for (auto& r : st.list_runs())
    if (same_depth(r.info.depth_setpoint_mm, depth)) v.runs.push_back(std::move(r));
  jobs::JobQueue q(st.db());
  v.sim_info = sim_at(q, depth, true);
  if (v.runs.empty() && !v.sim_info.job) throw HttpError(404, "no runs or simulation at " + depth_label(depth) + " mm");
  v.stats = field_stats(v.runs, depth);
  if (!v.sim_info.soil_model.empty()) v.soil_model = store::SoilModels(st.db()).by_name(v.sim_info.soil_model);
  v.role = sim_role(v.sim_info, depth, v.soil_model ? &*v.soil_model : nullptr);
  std::size_t k = 0;
  for (const auto& r : v.runs) {
    if (r.state != store::RunState::complete || !r.summary.mean_draft_n || !r.summary.steady_start_s) continue;
    Curve c;
    c.run = &r;
    c.colour = kRunColours[k++ % std::size(kRunColours)];
    c.label = "run " + std::to_string(r.id) + " (repeat " + std::to_string(r.info.repeat) + ")";
    st.draft_series(r.id, c.t, c.y);
    if (c.t.empty()) continue;
    c.mean = *r.summary.mean_draft_n;
    c.entry = entry_time(c.t, c.y, c.mean);
    c.scale = axis == XAxis::distance && r.info.speed_setpoint_mps > 0 ? r.info.speed_setpoint_mps : 1.0;
    c.win_start = *r.summary.steady_start_s;
    c.win_end = r.summary.steady_end_s.value_or(c.t.back());
    c.win_samples = count_in(c.t, c.win_start, c.win_end);
    c.sd = r.summary.draft_stddev_n;
    c.p2p = r.summary.draft_peak_to_peak_n;
    c.trend_share = window_trend_share(c.t, c.y, c.win_start, c.win_end);
    if (r.summary.steady_manual) c.label += ", window set by hand";
    v.field.push_back(std::move(c));
  }
  const auto& reps = v.sim_info.replicas;
  if (v.sim_info.result && !v.sim_info.result->time_s.empty()) {
    const auto& res = *v.sim_info.result;
    const std::string which = reps.empty() ? "simulation" : "simulation, replica 1 of " + std::to_string(reps.size());
    v.sim = sim_curve(res,
                      which + " (job " + std::to_string(v.sim_info.job->id) + ", " + res.preset + " preset" +
                          (res.levels_off ? ")" : "; it does not level off)"),
                      kSimColour, axis);
  }
  // The other beds: the same pass on independent samples of the soil, each from its own file.
  for (std::size_t r = 1; r < reps.size(); ++r) {
    const std::string name = "replica " + std::to_string(r + 1) + " of " + std::to_string(reps.size());
    if (reps[r].file.empty()) {
      v.replica_errors.push_back(name + ": the job's summary names no result file");
      continue;
    }
    try {
      const auto res = read_sim_curve(reps[r].file, true);
      if (res.time_s.empty()) throw Error(reps[r].file + ": no draft series");
      v.sim_replicas.push_back(
          sim_curve(res, name + (res.levels_off ? "" : " (it does not level off)"), kReplicaColour, axis));
    } catch (const std::exception& e) {
      v.replica_errors.push_back(name + ": " + e.what());
    }
  }
  return v;
}

// ---- the soil laboratory and the tine theory -------------------------------------------------

std::optional<double> number_at(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* at = &j;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return std::nullopt;
    at = &(*at)[k];
  }
  if (!at->is_number()) return std::nullopt;
  return at->get<double>();
}

namespace {
// An array of numbers; empty if it is missing or holds anything else.
std::vector<double> json_numbers(const nlohmann::json& j, const char* key) {
  std::vector<double> out;
  if (!j.is_object() || !j.contains(key) || !j[key].is_array()) return out;
  for (const auto& x : j[key]) {
    if (!x.is_number()) return {};
    out.push_back(x.get<double>());
  }
  return out;
}
}  // namespace

TriaxialView triaxial_view(store::SoilTestRecord record) {
  TriaxialView v;
  v.record = std::move(record);
  const auto& j = v.record.summary;
  if (j.is_object() && j.contains("sample")) {
    const auto& sample = j["sample"];
    v.porosity = json_number(sample, "porosity");
    v.bulk_porosity = json_number(sample, "bulk_porosity");
    v.spheres = json_number(sample, "spheres");
    v.bonds = json_number(sample, "bonds");
  }
  if (j.is_object() && j.contains("tests") && j["tests"].is_array())
    for (const auto& t : j["tests"]) {
      const auto p = json_number(t, "confining_kpa"), q = json_number(t, "peak_deviator_kpa");
      if (!p || !q) continue;
      TriaxialView::Test k;
      k.confining_kpa = *p;
      k.peak_deviator_kpa = *q;
      k.axial_strain_at_peak = json_number(t, "axial_strain_at_peak");
      k.residual_deviator_kpa = json_number(t, "residual_deviator_kpa");
      k.final_volumetric_strain = json_number(t, "final_volumetric_strain");
      k.bonds_broken = json_number(t, "bonds_broken");
      k.servo_max_error = json_number(t, "servo_max_error");
      v.tests.push_back(k);
    }
  if (j.is_object() && j.contains("mohr_coulomb") && j["mohr_coulomb"].is_object()) {
    const auto& f = j["mohr_coulomb"];
    const auto c = json_number(f, "cohesion_kpa"), phi = json_number(f, "friction_angle_deg");
    if (c && phi) {
      TriaxialView::Fit fit;
      fit.cohesion_kpa = *c;
      fit.friction_angle_deg = *phi;
      fit.residual_kpa = json_number(f, "residual_kpa");
      fit.cohesion_se_kpa = json_number(f, "cohesion_se_kpa");
      fit.points = static_cast<int>(json_number(f, "points").value_or(0));
      v.fit = fit;
    }
  }
  const auto& c = v.record.curves;
  if (c.is_object() && c.contains("tests") && c["tests"].is_array())
    for (const auto& t : c["tests"]) {
      TriaxialView::StrainCurve k;
      k.confining_kpa = json_number(t, "confining_kpa").value_or(0);
      k.axial_strain = json_numbers(t, "axial_strain");
      k.deviator_kpa = json_numbers(t, "deviator_kpa");
      const auto n = std::min(k.axial_strain.size(), k.deviator_kpa.size());
      k.axial_strain.resize(n), k.deviator_kpa.resize(n);
      if (n >= 2) v.curves.push_back(std::move(k));
    }
  return v;
}

std::optional<TriaxialView> newest_triaxial(store::SoilTests& tests, const std::string& soil) {
  if (soil.empty()) return std::nullopt;
  auto r = tests.newest_for(soil, "triaxial");
  if (!r) return std::nullopt;
  return triaxial_view(std::move(*r));
}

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

nlohmann::json TineTheory::to_json() const {
  nlohmann::json d = nlohmann::json::array();
  for (const auto& e : depths) d.push_back({{"depth_mm", e.depth_mm}, {"speed_mps", e.speed_mps}, {"draft_n", e.draft_n}});
  return {{"model", analysis::to_string(analysis::TineModel::godwin_spoor)},
          {"soil", soil},
          {"cohesion_kpa", cohesion_kpa},
          {"friction_angle_deg", friction_angle_deg},
          {"soil_tool_friction_deg", soil_tool_friction_deg},
          {"unit_weight_n_per_m3", unit_weight_n_per_m3},
          {"width_m", width_m},
          {"rake_deg", rake_deg},
          {"depths", d}};
}

namespace {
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
}  // namespace

// ---- the soil model --------------------------------------------------------------------------

SoilView load_soil(store::RunStore& st, const std::optional<std::string>& name) {
  SoilView v;
  store::SoilModels models(st.db());
  v.all = models.list();
  v.summary = study_summary(st, AsabeParams{});
  std::optional<store::SoilModel> m;
  if (name) {
    m = models.by_name(*name);
    if (!m) throw HttpError(404, "no soil model named '" + *name + "'");
  } else if (const auto* used = v.summary.soil_model()) {
    m = *used;
  } else if (!v.all.empty()) {
    m = v.all.back();  // calibrated, its passes not run yet
  } else {
    throw HttpError(404, "no calibrated soil model in this store yet: `furrow calibrate --depth-mm D` makes one "
                         "from the field runs at a depth");
  }
  v.model = std::move(*m);
  v.trials = soil_trials(v.model);
  store::SoilTests tests(st.db());
  v.lab_model = newest_triaxial(tests, v.model.name);
  v.lab_base = newest_triaxial(tests, v.model.base_preset);
  v.db_path = st.db().path();
  return v;
}

}  // namespace furrow::web
