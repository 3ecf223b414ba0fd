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

analysis::AsabeD497 asabe_from_query(const std::map<std::string, std::string>& q) {
  analysis::AsabeD497 p;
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

XRange parse_range(const std::string& s) {
  if (s == "compare") return XRange::compare;
  if (s == "full") return XRange::full;
  throw HttpError(400, "query parameter 'range': '" + s + "' is not compare or full");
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
const char* const kResidualColour = "#8c8c8c";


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
Curve sim_curve(const simlink::PassResult& res, std::string label, std::string colour, XAxis axis) {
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
  // The pass's rule: MSER-5 over the whole curve, or once the whole tool was in the soil (the
  // preset's "steady_from": "engagement"; docs/subsoiler.md, "Presets").
  c.rule = "MSER-5 from its start";
  try {
    if (const double engaged = res.steady_from_travel_m(c.label); engaged > 0) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "MSER-5 once the whole tool is in, from %.2f m of travel", engaged);
      c.rule = buf;
    }
  } catch (const Error&) {  // the preset asks, the summary does not say from where: the page still draws
    c.rule = "MSER-5 once the whole tool is in";
  }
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
      const auto res = simlink::PassResult::read(reps[r].file, true);
      if (res.time_s.empty()) throw Error(reps[r].file + ": no draft series");
      v.sim_replicas.push_back(
          sim_curve(res, name + (res.levels_off ? "" : " (it does not level off)"), kReplicaColour, axis));
    } catch (const std::exception& e) {
      v.replica_errors.push_back(name + ": " + e.what());
    }
  }
  return v;
}

std::optional<std::pair<double, double>> compare_range(const DepthView& v) {
  if (!v.sim || v.sim->t.empty()) return std::nullopt;
  double lo = 0, hi = -INFINITY;
  auto cover = [&](const Curve& c) {
    if (c.t.empty()) return;
    lo = std::min(lo, c.ax(c.t.front()));
    hi = std::max(hi, c.ax(c.t.back()));
  };
  cover(*v.sim);
  for (const auto& c : v.sim_replicas) cover(c);
  if (!(hi > lo)) return std::nullopt;
  const double margin = 0.04 * (hi - lo);
  return std::pair{lo - margin, hi + margin};
}

// ---- the soil model --------------------------------------------------------------------------

SoilView load_soil(store::RunStore& st, const std::optional<std::string>& name) {
  SoilView v;
  store::SoilModels models(st.db());
  v.all = models.list();
  v.summary = comparison::study_summary(st, analysis::AsabeD497{});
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
