#include "furrow/web/report.hpp"

#include "report_model.hpp"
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
// ---- depth report ----------------------------------------------------------------------------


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

std::string summary_table(const StudySummary& sum, const PageOptions& o, bool links) {
  const auto& ap = sum.asabe;
  std::string s = "<table class=\"summary\"><tr><th>depth / mm</th><th>field runs</th><th>field mean / N</th>"
                  "<th>field std. dev. / N</th><th>field range of run means / N</th><th>simulated mean / N</th>"
                  "<th>relative error / %</th><th>field fluctuation, peak-to-peak / N</th>"
                  "<th>simulated fluctuation, peak-to-peak / N</th><th>ASABE D497 (" +
                  html_escape(ap.texture) + ") / N</th></tr>\n";
  auto n = [](const std::optional<double>& v, int dec) { return v ? fmt(*v, dec) : std::string("&ndash;"); };
  bool any_rising = false;
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    const auto& f = e.field;
    const auto& sim = e.sim;
    s += "<tr><td>" + (links ? "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + "</a>"
                             : "<a href=\"#depth-" + depth_label(d) + "\">" + depth_label(d) + "</a>") +
         "</td>";
    s += "<td>" + (f ? std::to_string(f->runs) : std::string("0")) + "</td>";
    s += "<td>" + n(f ? std::optional(f->mean) : std::nullopt, 0) + "</td>";
    s += "<td>" + n(f ? std::optional(f->sd) : std::nullopt, 0) + "</td>";
    s += "<td>" + (f ? fmt(f->min, 0) + " &ndash; " + fmt(f->max, 0) : std::string("&ndash;")) + "</td>";
    // levels_off is null until the job is done, so only a done curve that rises is marked.
    const bool rising = sim.job && sim.rising();
    any_rising = any_rising || rising;
    std::string simtxt;
    if (!sim.job) simtxt = "no job";
    else if (sim.mean) {
      simtxt = fmt(*sim.mean, 0);
      if (rising) {
        simtxt += " <span class=\"rising\">&dagger; does not level off: rises " + n(sim.trend_n, 0) +
                  " N across its window</span>";
      }
    }
    else simtxt = html_escape(jobs::job_state_name(sim.job->state)) +
                  (sim.job->state == jobs::JobState::running ? " (" + fmt(100.0 * sim.job->progress, 0) + " %)" : std::string());
    s += "<td>" + simtxt + "</td>";
    s += "<td>" + n(e.relative_error_pct, 2) + (rising ? " &dagger;" : "") + "</td>";
    s += "<td>" + n(f ? std::optional(f->p2p) : std::nullopt, 0) + "</td>";
    s += "<td>" + n(sim.job ? sim.p2p : std::nullopt, 0) + "</td>";
    s += "<td>" + fmt(e.asabe_n, 0) + " (" + fmt(e.asabe_low_n, 0) + " &ndash; " + fmt(e.asabe_high_n, 0) + ")</td></tr>\n";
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
       fmt(ap.a, 3) + ", B = " + fmt(ap.b, 3) + ", C = " + fmt(ap.c, 3) + ", F<sub>i</sub> = " + fmt(ap.texture_factor(), 2) +
       ", W = " + std::to_string(ap.tools) + " tool(s), S in km/h, T in cm, range &plusmn;" + fmt(ap.range_pct, 0) +
       " %.</p>\n";
  return s;
}

std::string summary_chart(const StudySummary& sum, const std::string& id) {
  const AsabeParams& asabe = sum.asabe;
  SvgChart ch(960, 440);
  ch.id(id);
  ch.caption("Draft against depth: field, simulation and ASABE D497");
  ch.x_label("depth set-point / mm");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  std::vector<double> fx, fy, flo, fhi, sx, sy, rx, ry, depths;
  double speed_sum = 0;
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    depths.push_back(d);
    speed_sum += e.speed_mps;
    if (e.field) {
      fx.push_back(d);
      fy.push_back(e.field->mean);
      flo.push_back(e.field->min);
      fhi.push_back(e.field->max);
    }
    if (e.sim.job && e.sim.mean) {
      // A curve that does not level off has no steady value: its window mean is drawn apart.
      const bool rising = e.sim.rising();
      (rising ? rx : sx).push_back(d);
      (rising ? ry : sy).push_back(*e.sim.mean);
    }
  }
  const double lo = depths.empty() ? 150 : std::max(1.0, depths.front() - 30);
  const double hi = depths.empty() ? 300 : depths.back() + 30;
  const double speed = depths.empty() ? 1.0 : speed_sum / double(depths.size());
  ch.x_range(lo, hi);
  std::vector<double> ax, alo, ahi, anom;
  for (int i = 0; i <= 40; ++i) {
    const double d = lo + (hi - lo) * i / 40.0;
    ax.push_back(d);
    anom.push_back(asabe.draft_n(d, speed));
    alo.push_back(asabe.low_n(d, speed));
    ahi.push_back(asabe.high_n(d, speed));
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
  if (sum.depths.empty()) s += "<p>No runs or simulations yet.</p>\n";
  s += summary_table(sum, o, true);
  s += summary_chart(sum, "summary-chart");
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
  for (const auto& e : sum.depths) {
    const std::string d = depth_label(e.depth_setpoint_mm);
    s += ", <a href=\"#depth-" + d + "\">" + d + " mm</a>";
  }
  s += ".</p>\n<h2 id=\"summary\">Study summary</h2>\n";
  if (sum.depths.empty()) s += "<p>No runs or simulations.</p>\n";
  s += summary_table(sum, o, false);
  s += summary_chart(sum, "summary-chart");
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    s += "<h2 id=\"depth-" + depth_label(d) + "\">Depth " + depth_label(d) + " mm</h2>\n";
    s += depth_body(st, load_depth(st, d, axis), d, axis, o, true);
  }
  return page("Report", "", s);
}

}  // namespace furrow::web
