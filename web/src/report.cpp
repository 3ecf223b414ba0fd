#include "furrow/web/report.hpp"

#include "web_assets.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/web/sim_result.hpp"
#include "furrow/web/svg_chart.hpp"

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

namespace {

constexpr double kSameDepthMm = 0.5;
const char* const kRunColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"};
const char* const kSimColour = "#d62728";
const char* const kRisingSimColour = "#ff9896";  // the simulation's colour, pale: not a steady value
const char* const kAverageColour = "#111111";

bool same_depth(double a, double b) { return std::abs(a - b) < kSameDepthMm; }

// The depth set-points that have runs or jobs, ascending; values within 0.5 mm are one.
std::vector<double> study_depths(const std::vector<store::RunRow>& runs, const std::vector<jobs::Job>& jobs) {
  std::vector<double> all;
  for (const auto& r : runs) all.push_back(r.info.depth_setpoint_mm);
  for (const auto& j : jobs) all.push_back(j.params.depth_setpoint_mm);
  std::sort(all.begin(), all.end());
  std::vector<double> out;
  for (double d : all)
    if (out.empty() || !same_depth(out.back(), d)) out.push_back(d);
  return out;
}

struct FieldStats {
  int runs = 0;
  double mean = 0, sd = 0, min = 0, max = 0, p2p = 0, speed = 0;
};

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
  double sum = 0;
  for (double m : means) sum += m;
  f.mean = sum / double(means.size());
  double ss = 0;
  for (double m : means) ss += (m - f.mean) * (m - f.mean);
  f.sd = means.size() > 1 ? std::sqrt(ss / double(means.size() - 1)) : 0.0;
  f.min = *std::min_element(means.begin(), means.end());
  f.max = *std::max_element(means.begin(), means.end());
  double ps = 0;
  for (double v : p2p) ps += v;
  f.p2p = p2p.empty() ? 0.0 : ps / double(p2p.size());
  f.speed = speed / double(means.size());
  return f;
}

// The simulation at a depth: the newest done job (else the newest job), and its result.
struct SimInfo {
  std::optional<jobs::Job> job;
  std::optional<SimCurve> result;  // read from the job's result file
  std::string error;               // why the result could not be read
  std::optional<double> mean, p2p, steady_start;
  // Whether the window levels off, and its straight-line rise and share of its variance.
  std::optional<bool> levels_off;
  std::optional<double> trend_n, trend_share;
};

std::optional<double> json_number(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}

SimInfo sim_at(jobs::JobQueue& q, double depth, bool curve) {
  SimInfo s;
  s.job = q.for_depth(depth);
  if (!s.job || s.job->state != jobs::JobState::done) return s;
  if (!s.job->result_path.empty()) {
    try {
      s.result = read_sim_curve(s.job->result_path, curve);
      s.mean = s.result->steady_mean_n;
      s.p2p = s.result->peak_to_peak_n;
      s.steady_start = s.result->steady_start_s;
      s.levels_off = s.result->levels_off;
      s.trend_n = s.result->steady_trend_n;
      s.trend_share = s.result->steady_trend_share;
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
  if (s.job->summary.is_object() && s.job->summary.contains("levels_off") && s.job->summary["levels_off"].is_boolean())
    s.levels_off = s.job->summary["levels_off"].get<bool>();
  return s;
}

nlohmann::json opt_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json study_summary(store::RunStore& st, const AsabeParams& asabe) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  const auto all_jobs = q.list();
  nlohmann::json depths = nlohmann::json::array();
  for (double d : study_depths(runs, all_jobs)) {
    const auto f = field_stats(runs, d);
    const auto s = sim_at(q, d, false);
    nlohmann::json e;
    e["depth_setpoint_mm"] = d;
    const double speed = f ? f->speed : s.job ? s.job->params.speed_setpoint_mps : 1.0;
    e["speed_mps"] = speed;
    e["field"] = f ? nlohmann::json{{"runs", f->runs}, {"mean_draft_n", f->mean}, {"stddev_n", f->sd}, {"min_n", f->min},
                                    {"max_n", f->max}, {"peak_to_peak_n", f->p2p}}
                   : nlohmann::json(nullptr);
    if (s.job) {
      e["simulation"] = {{"job_id", s.job->id}, {"state", jobs::job_state_name(s.job->state)}, {"preset", s.job->params.preset},
                         {"percent", 100.0 * s.job->progress}, {"mean_draft_n", opt_json(s.mean)},
                         {"steady_start_s", opt_json(s.steady_start)}, {"peak_to_peak_n", opt_json(s.p2p)},
                         {"levels_off", s.levels_off ? nlohmann::json(*s.levels_off) : nlohmann::json(nullptr)},
                         {"steady_trend_n", opt_json(s.trend_n)}, {"steady_trend_share", opt_json(s.trend_share)},
                         {"error", s.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.error)}};
    } else {
      e["simulation"] = nullptr;
    }
    e["relative_error_pct"] = f && s.mean && f->mean != 0 ? nlohmann::json(100.0 * std::abs(f->mean - *s.mean) / f->mean)
                                                          : nlohmann::json(nullptr);
    const double nominal = asabe.draft_n(d, speed);
    e["asabe_d497"] = {{"draft_n", nominal}, {"low_n", nominal * (1 - asabe.range_pct / 100)},
                       {"high_n", nominal * (1 + asabe.range_pct / 100)}};
    depths.push_back(e);
  }
  return {{"asabe_d497", asabe.to_json()}, {"depths", depths}};
}

namespace {
// RFC 4180: a field holding a comma, quote or line break is quoted, its quotes doubled.
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\r\n") == std::string::npos) return v;
  std::string o = "\"";
  for (char c : v) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}
}  // namespace

std::string summary_csv(const nlohmann::json& summary) {
  std::string o =
      "depth_mm,speed_mps,field_runs,field_mean_n,field_stddev_n,field_min_n,field_max_n,field_peak_to_peak_n,"
      "sim_job,sim_state,sim_preset,sim_mean_n,sim_peak_to_peak_n,relative_error_pct,asabe_n,asabe_low_n,asabe_high_n,sim_levels_off\n";
  auto num = [](const nlohmann::json& v, int dec) { return v.is_number() ? fmt(v.get<double>(), dec) : std::string(); };
  for (const auto& e : summary["depths"]) {
    const auto& f = e["field"];
    const auto& s = e["simulation"];
    const auto& a = e["asabe_d497"];
    const nlohmann::json null;
    o += fmt(e["depth_setpoint_mm"].get<double>(), 1) + "," + fmt(e["speed_mps"].get<double>(), 3) + ",";
    o += (f.is_null() ? "" : std::to_string(f["runs"].get<int>())) + ",";
    for (const char* k : {"mean_draft_n", "stddev_n", "min_n", "max_n", "peak_to_peak_n"})
      o += num(f.is_null() ? null : f[k], 1) + ",";
    o += (s.is_null() ? "" : std::to_string(s["job_id"].get<std::int64_t>())) + ",";
    o += (s.is_null() ? "" : s["state"].get<std::string>()) + ",";
    o += (s.is_null() ? "" : csv_field(s["preset"].get<std::string>())) + ",";
    o += num(s.is_null() ? null : s["mean_draft_n"], 1) + "," + num(s.is_null() ? null : s["peak_to_peak_n"], 1) + ",";
    o += num(e["relative_error_pct"], 2) + ",";
    o += num(a["draft_n"], 1) + "," + num(a["low_n"], 1) + "," + num(a["high_n"], 1) + ",";
    o += std::string(s.is_null() || !s["levels_off"].is_boolean() ? "" : s["levels_off"].get<bool>() ? "1" : "0") + "\n";
  }
  return o;
}

// ---- HTML ------------------------------------------------------------------------------------

namespace {



std::string href(const std::string& path, const PageOptions& o) {
  if (o.token.empty()) return html_escape(path);
  std::string tok;
  for (unsigned char c : o.token) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') tok += static_cast<char>(c);
    else {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", c);
      tok += b;
    }
  }
  return html_escape(path + (path.find('?') == std::string::npos ? "?" : "&") + "token=" + tok);
}

std::string depth_label(double d) { return fmt(d, std::abs(d - std::round(d)) < 1e-9 ? 0 : 1); }

std::string nav(store::RunStore& st, const PageOptions& o) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  std::string s = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                  href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a>";
  for (double d : study_depths(runs, q.list()))
    s += "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + " mm</a>";
  return s + "</nav>\n";
}

std::string page(const std::string& title, const std::string& nav_html, const std::string& body, const std::string& script = "") {
  std::string p = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta name=\"viewport\" "
                  "content=\"width=device-width, initial-scale=1\">\n<title>" +
                  html_escape(title) + " - furrow</title>\n<style>\n" + assets::report_css + "</style>\n";
  if (!script.empty()) p += std::string("<script>\n") + assets::error_trap_js + "</script>\n";
  p += "</head><body>\n" + nav_html + "<pre id=\"js-errors\" class=\"err\" hidden></pre>\n" + body;
  if (!script.empty()) p += std::string("<script>\n") + assets::api_js + script + "</script>\n";
  return p + "</body></html>\n";
}

std::string num_or_dash(const std::optional<double>& v, int dec) { return v ? fmt(*v, dec) : "&ndash;"; }

std::string sim_state_text(const std::optional<jobs::Job>& j) {
  if (!j) return "none";
  std::string s = jobs::job_state_name(j->state);
  if (j->state == jobs::JobState::running) s += " (" + fmt(100.0 * j->progress, 0) + " %)";
  return s;
}

// ---- depth report ----------------------------------------------------------------------------

// A curve on the depth chart, in the chosen axis: x = (t - entry) * scale.
struct Curve {
  std::string label, colour;
  std::vector<double> t, y;  // full data, in the curve's own time
  double entry = 0, scale = 1;
  double win_start = 0, win_end = 0, mean = 0;  // window in the curve's own time
  std::size_t win_samples = 0;
  std::optional<double> sd, p2p;
  std::optional<double> trend_share;  // of the window: does it level off (analysis::SteadyState)?
  const store::RunRow* run = nullptr;
  std::vector<double> x() const {
    std::vector<double> v(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) v[i] = (t[i] - entry) * scale;
    return v;
  }
  double ax(double tt) const { return (tt - entry) * scale; }
};

// The straight-line trend's share of a window's variance, over the samples with t in
// [t0, t1]; empty with fewer than 3 of them.
std::optional<double> window_trend_share(const std::vector<double>& t, const std::vector<double>& y, double t0,
                                         double t1) {
  const auto w = analysis::window_stats_in_time(t, y, t0, t1);
  if (w.count < 3) return std::nullopt;
  return w.trend_share;
}

// The tool's entry: the first sample reaching 10 % of the steady mean.
double entry_time(const std::vector<double>& t, const std::vector<double>& y, double mean) {
  if (t.empty()) return 0;
  if (mean > 0)
    for (std::size_t i = 0; i < t.size(); ++i)
      if (y[i] >= 0.1 * mean) return t[i];
  return t.front();
}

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


struct DepthView {
  std::vector<Curve> field;
  std::optional<Curve> sim;
  SimInfo sim_info;
  std::vector<store::RunRow> runs;  // every run at the depth
  std::optional<FieldStats> stats;
};

DepthView load_depth(store::RunStore& st, double depth, XAxis axis) {
  DepthView v;
  for (auto& r : st.list_runs())
    if (same_depth(r.info.depth_setpoint_mm, depth)) v.runs.push_back(std::move(r));
  jobs::JobQueue q(st.db());
  v.sim_info = sim_at(q, depth, true);
  if (v.runs.empty() && !v.sim_info.job) throw HttpError(404, "no runs or simulation at " + depth_label(depth) + " mm");
  v.stats = field_stats(v.runs, depth);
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
  if (v.sim_info.result && !v.sim_info.result->time_s.empty()) {
    const auto& res = *v.sim_info.result;
    Curve c;
    c.colour = kSimColour;
    c.label = "simulation (job " + std::to_string(v.sim_info.job->id) + ", " + res.preset + " preset" +
              (res.levels_off ? ")" : "; it does not level off)");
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
    v.sim = std::move(c);
  }
  return v;
}

std::string depth_chart_svg(const DepthView& v, double depth, XAxis axis, bool interactive, const std::string& id) {
  SvgChart ch(960, 460);
  ch.id(id);
  ch.caption("Draft at " + depth_label(depth) + " mm: field runs, their average and the simulation");
  ch.x_label(axis == XAxis::time ? "time since the tool entered the soil / s" : "distance travelled since entry / m");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  std::vector<Curve> all = v.field;
  if (v.sim) all.push_back(*v.sim);
  for (const auto& c : all) ch.x_band(c.ax(c.win_start), c.ax(c.win_end), c.colour, 0.10);
  std::vector<std::vector<double>> xs;
  std::vector<const std::vector<double>*> ys;
  for (const auto& c : v.field) {
    xs.push_back(c.x());
    ys.push_back(&c.y);
    ch.line(c.label, c.colour, xs.back(), c.y, 1.0);
  }
  if (v.sim) ch.line(v.sim->label, v.sim->colour, v.sim->x(), v.sim->y, 1.6);
  if (v.field.size() >= 2) {
    std::vector<double> gx, gy;
    average_curve(xs, ys, gx, gy);
    if (!gx.empty()) {
      ch.line("average of the " + std::to_string(v.field.size()) + " field runs", kAverageColour, gx, gy, 1.6, true);
      // The field mean (mean of the runs' window means) over the span their windows share.
      double a = -INFINITY, b = INFINITY;
      for (const auto& c : v.field) a = std::max(a, c.ax(c.win_start)), b = std::min(b, c.ax(c.win_end));
      if (!(b > a)) a = gx.front(), b = gx.back();
      if (v.stats) ch.h_segment(a, b, v.stats->mean, kAverageColour, 2.5, true);
    }
  }
  for (const auto& c : all) ch.h_segment(c.ax(c.win_start), c.ax(c.win_end), c.mean, c.colour, 3.0);
  ch.legend_note("steady window (shaded) and its mean (thick line)", "#777777", true);
  if (interactive)
    for (const auto& c : v.field) {
      const std::string common = "data-run=\"" + std::to_string(c.run->id) + "\" data-offset=\"" + fmt(c.entry, 6) +
                                 "\" data-scale=\"" + fmt(c.scale, 6) + "\"";
      ch.handle(c.ax(c.win_start), c.colour, common + " data-edge=\"start\"");
      ch.handle(c.ax(c.win_end), c.colour, common + " data-edge=\"end\"");
    }
  return ch.render();
}

std::string depth_tables(const DepthView& v, bool interactive) {
  std::string s = "<table class=\"windows\"><tr><th class=\"l\">curve</th><th>steady window / s</th><th>samples in it</th>"
                  "<th>mean / N</th><th>std. dev. / N</th><th>peak-to-peak / N</th>"
                  "<th>levels off? (trend's share of the variance)</th><th class=\"l\">window</th>";
  if (interactive) s += "<th class=\"l noprint\">move the window (run time, s)</th>";
  s += "</tr>\n";
  auto row = [&](const Curve& c, const std::string& how, const std::string& form) {
    s += "<tr><td class=\"l\"><span class=\"swatch\" style=\"background:" + c.colour + "\"></span>" + html_escape(c.label) +
         "</td><td>" + fmt(c.win_start, 2) + " &ndash; " + fmt(c.win_end, 2) + "</td><td>" + std::to_string(c.win_samples) +
         "</td><td>" + fmt(c.mean, 0) + "</td><td>" + num_or_dash(c.sd, 0) + "</td><td>" + num_or_dash(c.p2p, 0) +
         "</td><td>" +
         (c.trend_share ? std::string(*c.trend_share < analysis::SteadyState::kLevelTrendShare ? "yes" : "<b>no</b>") +
                              " (" + fmt(*c.trend_share, 2) + ")"
                        : std::string("&ndash;")) +
         "</td><td class=\"l\">" + how + "</td>";
    if (interactive) s += "<td class=\"l noprint\">" + form + "</td>";
    s += "</tr>\n";
  };
  for (const auto& c : v.field) {
    const std::string id = std::to_string(c.run->id);
    const std::string form = "<form class=\"window\" data-run=\"" + id + "\"><input name=\"start_s\" type=\"number\" step=\"any\" value=\"" +
                             fmt(c.win_start, 3) + "\" aria-label=\"start of the window of run " + id +
                             "\"> &ndash; <input name=\"end_s\" type=\"number\" step=\"any\" value=\"" + fmt(c.win_end, 3) +
                             "\" aria-label=\"end of the window of run " + id + "\"> <button type=\"submit\">set</button> "
                             "<button class=\"reset\" type=\"button\">automatic</button></form>";
    row(c, c.run->summary.steady_manual ? "set by hand" : "MSER-5", form);
  }
  if (v.sim) row(*v.sim, "simulation (MSER-5 from its start)", "");
  s += "</table>\n";
  if (interactive)
    s += "<p class=\"note noprint\">Drag a run's dashed handles on the chart, or type the window in the run's own time, "
         "to set its steady window by hand; the table, the study summary and /api/summary follow. "
         "&ldquo;automatic&rdquo; goes back to MSER-5. <span id=\"window-status\"></span></p>\n";
  return s;
}

std::string depth_body(store::RunStore&, const DepthView& v, double depth, XAxis axis, const PageOptions& o,
                       bool in_document) {
  const std::string d = depth_label(depth);
  std::string s;
  if (!in_document) {
    s += "<h1>Depth " + d + " mm: measured and simulated draft</h1>\n<p class=\"noprint\">x axis: ";
    s += axis == XAxis::time ? "<b>time</b>" : "<a href=\"" + href("/report/depth/" + d + "?axis=time", o) + "\">time</a>";
    s += " | ";
    s += axis == XAxis::distance ? "<b>distance</b>"
                                 : "<a href=\"" + href("/report/depth/" + d + "?axis=distance", o) + "\">distance</a>";
    s += "</p>\n";
  }
  s += "<p>";
  if (v.stats)
    s += "Field mean of " + std::to_string(v.stats->runs) + " run(s): <b>" + fmt(v.stats->mean, 0) + " N</b> (std. dev. " +
         fmt(v.stats->sd, 0) + " N, " + fmt(v.stats->min, 0) + " to " + fmt(v.stats->max, 0) + " N). ";
  else
    s += "No complete field run at this depth. ";
  if (v.sim_info.mean) {
    s += "Simulated: <b>" + fmt(*v.sim_info.mean, 0) + " N</b>";
    if (v.stats && v.stats->mean != 0)
      s += ", relative error " + fmt(100.0 * std::abs(v.stats->mean - *v.sim_info.mean) / v.stats->mean, 1) + " %";
    s += ". ";
  } else {
    s += "Simulation: " + html_escape(sim_state_text(v.sim_info.job)) + ". ";
  }
  s += "</p>\n";
  if (!v.sim_info.error.empty()) s += "<p class=\"err\">Simulated curve not shown: " + html_escape(v.sim_info.error) + "</p>\n";
  if (v.field.empty() && !v.sim) s += "<p>No curve to draw yet.</p>\n";
  else s += depth_chart_svg(v, depth, axis, o.interactive && !in_document, in_document ? "depth-chart-" + d : "depth-chart");
  s += "<p class=\"note\">Curves are aligned at the tool's entry (the first sample reaching 10 % of the curve's steady "
       "mean)";
  if (axis == XAxis::distance) s += "; distance = time &times; the run's speed set-point";
  s += ". Windows are in each curve's own time. Lines are drawn from the first, lowest, highest and last sample of each "
       "pixel column; every number is computed from all samples.</p>\n";
  s += depth_tables(v, o.interactive && !in_document);
  std::vector<const store::RunRow*> others;
  for (const auto& r : v.runs)
    if (r.state != store::RunState::complete) others.push_back(&r);
  if (!others.empty()) {
    s += "<p class=\"note\">Not drawn:";
    for (const auto* r : others) s += " run " + std::to_string(r->id) + " (" + html_escape(store::run_state_name(r->state)) + ")";
    s += ".</p>\n";
  }
  return s;
}

// ---- study summary ---------------------------------------------------------------------------

std::string summary_table(const nlohmann::json& sum, const PageOptions& o, bool links) {
  const auto& ap = sum["asabe_d497"];
  std::string s = "<table class=\"summary\"><tr><th>depth / mm</th><th>field runs</th><th>field mean / N</th>"
                  "<th>field std. dev. / N</th><th>field range of run means / N</th><th>simulated mean / N</th>"
                  "<th>relative error / %</th><th>field fluctuation, peak-to-peak / N</th>"
                  "<th>simulated fluctuation, peak-to-peak / N</th><th>ASABE D497 (" +
                  html_escape(ap["texture"].get<std::string>()) + ") / N</th></tr>\n";
  auto n = [](const nlohmann::json& v, int dec) { return v.is_number() ? fmt(v.get<double>(), dec) : std::string("&ndash;"); };
  bool any_rising = false;
  for (const auto& e : sum["depths"]) {
    const double d = e["depth_setpoint_mm"].get<double>();
    const auto& f = e["field"];
    const auto& sim = e["simulation"];
    const nlohmann::json null;
    s += "<tr><td>" + (links ? "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + "</a>"
                             : "<a href=\"#depth-" + depth_label(d) + "\">" + depth_label(d) + "</a>") +
         "</td>";
    s += "<td>" + (f.is_null() ? std::string("0") : std::to_string(f["runs"].get<int>())) + "</td>";
    s += "<td>" + n(f.is_null() ? null : f["mean_draft_n"], 0) + "</td>";
    s += "<td>" + n(f.is_null() ? null : f["stddev_n"], 0) + "</td>";
    s += "<td>" + (f.is_null() ? std::string("&ndash;") : n(f["min_n"], 0) + " &ndash; " + n(f["max_n"], 0)) + "</td>";
    // levels_off is null until the job is done, so only a done curve that rises is marked.
    const bool rising = !sim.is_null() && sim["levels_off"] == false;
    any_rising = any_rising || rising;
    std::string simtxt;
    if (sim.is_null()) simtxt = "no job";
    else if (sim["mean_draft_n"].is_number()) {
      simtxt = n(sim["mean_draft_n"], 0);
      if (rising) {
        simtxt += " <span class=\"rising\">&dagger; does not level off: rises " + n(sim["steady_trend_n"], 0) +
                  " N across its window</span>";
      }
    }
    else simtxt = html_escape(sim["state"].get<std::string>()) +
                  (sim["state"] == "running" ? " (" + n(sim["percent"], 0) + " %)" : std::string());
    s += "<td>" + simtxt + "</td>";
    s += "<td>" + n(e["relative_error_pct"], 2) + (rising ? " &dagger;" : "") + "</td>";
    s += "<td>" + n(f.is_null() ? null : f["peak_to_peak_n"], 0) + "</td>";
    s += "<td>" + n(sim.is_null() ? null : sim["peak_to_peak_n"], 0) + "</td>";
    const auto& a = e["asabe_d497"];
    s += "<td>" + n(a["draft_n"], 0) + " (" + n(a["low_n"], 0) + " &ndash; " + n(a["high_n"], 0) + ")</td></tr>\n";
  }
  s += "</table>\n";
  s += "<p class=\"note\">Field mean: the mean of the complete runs' steady-state means (each over its steady window, "
       "MSER-5 or set by hand); std. dev. and range are over those run means. Relative error = |field &minus; simulated| "
       "/ field. " +
       std::string(any_rising ? "&dagger; The simulated curve does not level off: a straight-line rise makes a quarter "
                                "or more of the variance of its MSER-5 window, so its mean is that of a curve still "
                                "rising, not a steady value, and the relative error compares the field with a point on "
                                "that rise. "
                              : "") +
       "Fluctuation: the peak-to-peak draft within the steady window (field: mean over the runs). ASABE D497: "
       "D = F<sub>i</sub> (A + B S + C S<sup>2</sup>) W T with A = " +
       fmt(ap["a"].get<double>(), 3) + ", B = " + fmt(ap["b"].get<double>(), 3) + ", C = " + fmt(ap["c"].get<double>(), 3) +
       ", F<sub>i</sub> = " + fmt(ap["f_i"].get<double>(), 2) + ", W = " + std::to_string(ap["tools"].get<int>()) +
       " tool(s), S in km/h, T in cm, range &plusmn;" + fmt(ap["range_pct"].get<double>(), 0) + " %.</p>\n";
  return s;
}

std::string summary_chart(const nlohmann::json& sum, const AsabeParams& asabe, const std::string& id) {
  SvgChart ch(960, 440);
  ch.id(id);
  ch.caption("Draft against depth: field, simulation and ASABE D497");
  ch.x_label("depth set-point / mm");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  std::vector<double> fx, fy, flo, fhi, sx, sy, rx, ry, depths;
  double speed_sum = 0;
  for (const auto& e : sum["depths"]) {
    const double d = e["depth_setpoint_mm"].get<double>();
    depths.push_back(d);
    speed_sum += e["speed_mps"].get<double>();
    const auto& f = e["field"];
    if (!f.is_null()) {
      fx.push_back(d);
      fy.push_back(f["mean_draft_n"].get<double>());
      flo.push_back(f["min_n"].get<double>());
      fhi.push_back(f["max_n"].get<double>());
    }
    const auto& s = e["simulation"];
    if (!s.is_null() && s["mean_draft_n"].is_number()) {
      // A curve that does not level off has no steady value: its window mean is drawn apart.
      const bool rising = s["levels_off"] == false;
      (rising ? rx : sx).push_back(d);
      (rising ? ry : sy).push_back(s["mean_draft_n"].get<double>());
    }
  }
  const double lo = depths.empty() ? 150 : std::max(1.0, depths.front() - 30);
  const double hi = depths.empty() ? 300 : depths.back() + 30;
  const double speed = depths.empty() ? 1.0 : speed_sum / double(depths.size());
  ch.x_range(lo, hi);
  std::vector<double> ax, alo, ahi, anom;
  for (int i = 0; i <= 40; ++i) {
    const double d = lo + (hi - lo) * i / 40.0;
    const double v = asabe.draft_n(d, speed);
    ax.push_back(d);
    anom.push_back(v);
    alo.push_back(v * (1 - asabe.range_pct / 100));
    ahi.push_back(v * (1 + asabe.range_pct / 100));
  }
  ch.area("ASABE D497, " + asabe.texture + " (F_i " + fmt(asabe.texture_factor(), 2) + "), +/-" + fmt(asabe.range_pct, 0) +
              " % at " + fmt(speed, 2) + " m/s",
          "#2ca02c", ax, alo, ahi, 0.16);
  ch.line("ASABE D497 nominal", "#2ca02c", ax, anom, 1.5, true);
  ch.points("field mean, bars: range of the run means", "#1f77b4", fx, fy, flo, fhi, false);
  if (!sx.empty() || rx.empty()) ch.points("simulated mean", kSimColour, sx, sy, {}, {}, true);
  if (!rx.empty())
    ch.points("simulated, does not level off: the mean of its MSER-5 window", kRisingSimColour, rx, ry, {}, {}, true);
  return ch.render();
}

std::string asabe_form(const AsabeParams& a, const PageOptions& o) {
  std::string s = "<form class=\"asabe noprint\" method=\"get\" action=\"/report/summary\">ASABE D497 band: texture "
                  "<select name=\"texture\">";
  for (const char* t : {"fine", "medium", "coarse"})
    s += std::string("<option") + (a.texture == t ? " selected" : "") + ">" + t + "</option>";
  s += "</select> A <input name=\"a\" size=\"5\" value=\"" + fmt(a.a, 3) + "\"> B <input name=\"b\" size=\"5\" value=\"" +
       fmt(a.b, 3) + "\"> C <input name=\"c\" size=\"5\" value=\"" + fmt(a.c, 3) + "\"> range &plusmn;<input name=\"range_pct\" "
       "size=\"3\" value=\"" + fmt(a.range_pct, 0) + "\"> % F<sub>i</sub> <input name=\"f_i\" size=\"4\" placeholder=\"texture\" value=\"" +
       (a.f_i ? fmt(*a.f_i, 3) : std::string()) + "\"> tools <input name=\"tools\" size=\"2\" value=\"" +
       std::to_string(a.tools) + "\">";
  if (!o.token.empty()) s += "<input type=\"hidden\" name=\"token\" value=\"" + html_escape(o.token) + "\">";
  s += " <button type=\"submit\">draw</button></form>\n";
  return s;
}

// ---- live ------------------------------------------------------------------------------------


}  // namespace

std::string runs_page(store::RunStore& st, std::optional<double> depth, const PageOptions& o) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  std::string s = "<h1>Runs</h1>\n<p class=\"noprint\">Depth: ";
  s += depth ? "<a href=\"" + href("/report/runs", o) + "\">all</a>" : std::string("<b>all</b>");
  for (double d : study_depths(runs, {})) {
    s += " | ";
    if (depth && same_depth(*depth, d)) s += "<b>" + depth_label(d) + " mm</b>";
    else s += "<a href=\"" + href("/report/runs?depth_mm=" + depth_label(d), o) + "\">" + depth_label(d) + " mm</a>";
  }
  s += "</p>\n<table class=\"runs\"><tr><th>id</th><th class=\"l\">name</th><th class=\"l\">state</th><th>depth / mm</th>"
       "<th>speed / (m/s)</th><th>repeat</th><th>duration / s</th><th>samples</th><th>frames lost</th>"
       "<th>mean draft / N</th><th class=\"l\">simulation at its depth</th></tr>\n";
  std::map<std::pair<long, long>, std::string> sim_state;  // by depth and speed, in 0.1 mm and mm/s
  std::size_t shown = 0;
  for (const auto& r : runs) {
    if (depth && !same_depth(r.info.depth_setpoint_mm, *depth)) continue;
    ++shown;
    const auto key = std::make_pair(std::lround(r.info.depth_setpoint_mm * 10), std::lround(r.info.speed_setpoint_mps * 1000));
    if (!sim_state.count(key)) {
      auto j = q.for_depth(r.info.depth_setpoint_mm, r.info.speed_setpoint_mps);
      sim_state[key] = j ? "job " + std::to_string(j->id) + ": " + sim_state_text(j) : "none";
    }
    s += "<tr><td><a href=\"" + href("/report/depth/" + depth_label(r.info.depth_setpoint_mm), o) + "\">" +
         std::to_string(r.id) + "</a></td><td class=\"l\">" + html_escape(r.info.name) + "</td><td class=\"l\">" +
         html_escape(store::run_state_name(r.state)) + "</td><td>" + depth_label(r.info.depth_setpoint_mm) + "</td><td>" +
         fmt(r.info.speed_setpoint_mps, 2) + "</td><td>" + std::to_string(r.info.repeat) + "</td><td>" +
         fmt(r.summary.duration_s, 2) + "</td><td>" + std::to_string(r.summary.sample_count) + "</td><td>" +
         std::to_string(r.summary.counters.frames_lost) + "</td><td>" + num_or_dash(r.summary.mean_draft_n, 0) +
         (r.summary.steady_manual ? " <span title=\"steady window set by hand\">(window by hand)</span>" : "") +
         "</td><td class=\"l\">" + html_escape(sim_state[key]) + "</td></tr>\n";
  }
  s += "</table>\n";
  if (shown == 0) s += "<p>No runs" + std::string(depth ? " at this depth" : "") + " yet.</p>\n";
  s += "<p class=\"note\">Mean draft: over the run's steady window (MSER-5, or set by hand on the depth report).</p>\n";
  return page("Runs", nav(st, o), s);
}

std::string depth_page(store::RunStore& st, double depth, XAxis axis, const PageOptions& o) {
  const auto v = load_depth(st, depth, axis);
  return page("Depth " + depth_label(depth) + " mm", nav(st, o), depth_body(st, v, depth, axis, o, false),
              o.interactive && !v.field.empty() ? assets::depth_js : "");
}

std::string summary_page(store::RunStore& st, const AsabeParams& asabe, const PageOptions& o) {
  const auto sum = study_summary(st, asabe);
  std::string s = "<h1>Study summary: field draft against the DEM simulation</h1>\n";
  if (sum["depths"].empty()) s += "<p>No runs or simulations yet.</p>\n";
  s += summary_table(sum, o, true);
  s += summary_chart(sum, asabe, "summary-chart");
  s += asabe_form(asabe, o);
  s += "<p class=\"noprint\">The table as <a href=\"" + href("/api/summary?format=csv", o) + "\">CSV</a> or <a href=\"" +
       href("/api/summary", o) + "\">JSON</a>.</p>\n";
  return page("Study summary", nav(st, o), s);
}

std::string live_page(const PageOptions& o) {
  const int w = 960, h = 380;
  const double left = 74, top = 14, pw = w - 16 - left, ph = h - 50 - top;
  std::string s = "<h1>Live draft</h1>\n<div class=\"cards\">"
                  "<div class=\"card\"><div class=\"k\">draft now</div><div class=\"big\"><span id=\"value\">&ndash;</span> N</div></div>"
                  "<div class=\"card\"><div class=\"k\">mean so far (<span id=\"mean-count\">0</span> samples of run "
                  "<span id=\"run\">&ndash;</span> seen here)</div><div class=\"big\"><span id=\"mean\">&ndash;</span> N</div></div>"
                  "<div class=\"card\"><div class=\"k\">frames lost</div><div class=\"big\" id=\"frames-lost\">&ndash;</div></div>"
                  "<div class=\"card\"><div class=\"k\">link</div><div class=\"big\" id=\"link\">&ndash;</div>"
                  "<div class=\"k\"><span id=\"rate\">&ndash;</span> frames/s; stream <span id=\"stream\">connecting</span>, "
                  "<span id=\"events\">0</span> events</div></div></div>\n";
  s += "<svg class=\"chart\" id=\"live-chart\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) + "\" width=\"" +
       std::to_string(w) + "\" height=\"" + std::to_string(h) + "\" role=\"img\" aria-label=\"live draft\" data-plot-left=\"" +
       fmt(left, 1) + "\" data-plot-top=\"" + fmt(top, 1) + "\" data-plot-width=\"" + fmt(pw, 1) + "\" data-plot-height=\"" +
       fmt(ph, 1) + "\">\n<defs><clipPath id=\"clip-live\"><rect x=\"" + fmt(left, 1) + "\" y=\"" + fmt(top, 1) +
       "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) + "\"/></clipPath></defs>\n<rect x=\"" + fmt(left, 1) +
       "\" y=\"" + fmt(top, 1) + "\" width=\"" + fmt(pw, 1) + "\" height=\"" + fmt(ph, 1) +
       "\" fill=\"#fff\" stroke=\"#444\"/>\n<g font-size=\"12\" fill=\"#222\"><g id=\"live-xticks\"></g><g id=\"live-yticks\"></g>"
       "<text x=\"" + fmt(left + pw / 2, 1) + "\" y=\"" + fmt(top + ph + 36, 1) +
       "\" text-anchor=\"middle\">sample time of the run / s (last 20 s)</text><text transform=\"translate(16 " +
       fmt(top + ph / 2, 1) + ") rotate(-90)\" text-anchor=\"middle\">draft / N</text></g>\n"
       "<path id=\"live-path\" class=\"curve\" clip-path=\"url(#clip-live)\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" d=\"\"/>\n</svg>\n";
  s += "<p class=\"note\">Fed by /api/live (decimated to at most 50 events/s); link state and frames lost from /api/status "
       "every second. The mean is over the samples of the open run that reached this page.</p>\n";
  const std::string navs = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                           href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a></nav>\n";
  return page("Live", navs, s, assets::live_js);
}

std::string report_document(store::RunStore& st, const AsabeParams& asabe, XAxis axis) {
  PageOptions o;
  o.interactive = false;
  const auto sum = study_summary(st, asabe);
  std::string s = "<h1>furrow report: field draft against the DEM simulation</h1>\n<p class=\"note\">Generated " +
                  utc_now_iso8601() + " from " + html_escape(std::filesystem::path(st.db().path()).filename().string()) +
                  ". Sections: <a href=\"#summary\">study summary</a>";
  for (const auto& e : sum["depths"]) {
    const std::string d = depth_label(e["depth_setpoint_mm"].get<double>());
    s += ", <a href=\"#depth-" + d + "\">" + d + " mm</a>";
  }
  s += ".</p>\n<h2 id=\"summary\">Study summary</h2>\n";
  if (sum["depths"].empty()) s += "<p>No runs or simulations.</p>\n";
  s += summary_table(sum, o, false);
  s += summary_chart(sum, asabe, "summary-chart");
  for (const auto& e : sum["depths"]) {
    const double d = e["depth_setpoint_mm"].get<double>();
    s += "<h2 id=\"depth-" + depth_label(d) + "\">Depth " + depth_label(d) + " mm</h2>\n";
    s += depth_body(st, load_depth(st, d, axis), d, axis, o, true);
  }
  return page("Report", "", s);
}

}  // namespace furrow::web
