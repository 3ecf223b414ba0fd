// The depth page: the field runs at one depth set-point with their steady windows, their average and the simulated curve.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/text.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web::pages {
// ---- depth report ----------------------------------------------------------------------------
// ---- depth report ----------------------------------------------------------------------------


std::string depth_chart_svg(const DepthView& v, double depth, XAxis axis, bool interactive, const std::string& id) {
  SvgChart ch(960, 460);
  ch.id(id);
  const auto nrep = v.sim_info.replicas.size();
  ch.caption("Draft at " + depth_label(depth) + " mm: field runs, their average and the simulation" +
             (nrep > 1 ? " (" + std::to_string(nrep) + " replicas)" : ""));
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
  // The other replicas pale and thin under the first, so the beds' scatter shows without
  // hiding the curve whose window is shaded.
  for (std::size_t r = 0; r < v.sim_replicas.size(); ++r) {
    const auto& c = v.sim_replicas[r];
    ch.line(r == 0 ? "other replicas (" + std::to_string(v.sim_replicas.size()) + " more beds)" : "", c.colour, c.x(), c.y, 1.0);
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
  if (v.sim && nrep > 1 && v.sim_info.mean) {
    ch.h_segment(v.sim->ax(v.sim->win_start), v.sim->ax(v.sim->win_end), *v.sim_info.mean, kSimColour, 2.0, true);
    // A line with no points: only its legend entry, dashed like the segment.
    ch.line("mean of the " + std::to_string(nrep) + " replicas (dashed)", kSimColour, {}, {}, 2.0, true);
  }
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
  for (const auto& c : v.sim_replicas) row(c, "another bed (MSER-5 from its start)", "");
  s += "</table>\n";
  if (interactive)
    s += "<p class=\"note noprint\">Drag a run's dashed handles on the chart, or type the window in the run's own time, "
         "to set its steady window by hand; the table, the study summary and /api/summary follow. "
         "&ldquo;automatic&rdquo; goes back to MSER-5. <span id=\"window-status\"></span></p>\n";
  return s;
}

std::string depth_body(store::RunStore&, const DepthView& v, double depth, XAxis axis, const PageOptions& o,
                       bool in_document) {
  const auto& si = v.sim_info;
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
  if (si.mean) {
    // Several replicas: the value compared is their mean, with the beds' scatter beside it.
    if (si.replicas.size() > 1)
      s += "Simulated: " + std::to_string(si.replicas.size()) + " replicas, mean <b>" + fmt(*si.mean, 0) + " N</b>, sd " +
           (si.spread_n ? fmt(*si.spread_n, 0) : std::string("&ndash;")) + " N";
    else
      s += "Simulated: <b>" + fmt(*si.mean, 0) + " N</b>";
    if (v.stats && v.stats->mean != 0)
      s += ", relative error " + fmt(100.0 * std::abs(v.stats->mean - *si.mean) / v.stats->mean, 1) + " %";
    s += ". ";
  } else {
    s += "Simulation: " + html_escape(sim_state_text(si.job)) + ". ";
  }
  if (v.soil_model) {
    const auto& m = *v.soil_model;
    s += "Soil: the calibrated model <a href=\"" + soil_href(m, o, in_document, false) + "\">" + html_escape(m.name) +
         "</a> (" + soil_unknown(m) + " " + sci_html(m.strength_pa) + " Pa, trained at " + depth_label(m.depth_setpoint_mm) + " mm): " +
         (v.role == SimRole::training ? "this is its training depth, where the strength was fitted to the field."
                                      : "a held-out prediction, at a depth the model was not fitted to.");
  } else if (!si.soil_model.empty()) {
    s += "Soil: model " + html_escape(si.soil_model) + ", which is no longer in the store.";
  } else if (si.job) {
    s += "Soil: preset " + html_escape(si.job->params.preset) + " (Table 1 as printed).";
  }
  s += "</p>\n";
  if (!si.error.empty()) s += "<p class=\"err\">Simulated curve not shown: " + html_escape(si.error) + "</p>\n";
  for (const auto& e : v.replica_errors) s += "<p class=\"err\">Not drawn: " + html_escape(e) + "</p>\n";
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

}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string depth_page(store::RunStore& st, double depth, XAxis axis, const PageOptions& o) {
  const auto v = load_depth(st, depth, axis);
  return page("Depth " + depth_label(depth) + " mm", nav(st, o), depth_body(st, v, depth, axis, o, false),
              o.interactive && !v.field.empty() ? assets::depth_js : "");
}

}  // namespace furrow::web
