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
#include "furrow/web/report_text.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web::pages {
// ---- depth report ----------------------------------------------------------------------------

namespace {
// The chart's axis, as its label and the table's columns name it.
std::string axis_name(XAxis axis) {
  return axis == XAxis::time ? "time since the tool entered the soil / s" : "distance travelled since entry / m";
}
}  // namespace

std::string depth_chart_svg(const DepthView& v, double depth, XAxis axis, bool interactive, const std::string& id,
                            const std::optional<std::pair<double, double>>& range) {
  SvgChart ch(960, 460);
  ch.id(id);
  const auto nrep = v.sim_info.replicas.size();
  ch.caption("Draft at " + depth_label(depth) + " mm: field runs, their average and the simulation" +
             (nrep > 1 ? " (" + std::to_string(nrep) + " replicas)" : "") +
             (range ? ", over the simulated pass" : ""));
  ch.x_label(axis_name(axis) + (range ? " (the simulated pass; the field runs go on)" : ""));
  if (range) ch.x_range(range->first, range->second);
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
  if (v.sim) {
    ch.line(v.sim->label, v.sim->colour, v.sim->x(), v.sim->y, 1.6);
    ch.line_attrs("data-series=\"simulation\"");
  }
  if (v.field.size() >= 2) {
    std::vector<double> gx, gy;
    average_curve(xs, ys, gx, gy);
    if (!gx.empty()) {
      ch.line("average of the " + std::to_string(v.field.size()) + " field runs", kAverageColour, gx, gy, 1.6, true);
      // The field mean (mean of the runs' window means) over the span their windows share.
      double a = -INFINITY, b = INFINITY;
      for (const auto& c : v.field) a = std::max(a, c.ax(c.win_start)), b = std::min(b, c.ax(c.win_end));
      if (!(b > a)) a = gx.front(), b = gx.back();
      if (v.stats && !range) ch.h_segment(a, b, v.stats->mean, kAverageColour, 2.5, true);
    }
  }
  // Over the simulated pass the field's windows are mostly further on: its mean is drawn across
  // the whole range, to compare the simulated curve with.
  if (range && v.stats) {
    ch.h_segment(range->first, range->second, v.stats->mean, kAverageColour, 2.5, true);
    ch.line("field mean of the runs' steady windows, " + fmt(v.stats->mean, 0) + " N (dashed)", kAverageColour, {}, {}, 2.5, true);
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

std::string depth_tables(const DepthView& v, XAxis axis, bool interactive) {
  // The windows on the chart's axis (since each curve's entry), and where that entry is in the
  // curve's own time (a run's sample time, the API's).
  const std::string base = axis == XAxis::time ? "time since entry / s" : "distance since entry / m";
  std::string s = "<table class=\"windows\"><tr><th class=\"l\">curve</th><th>steady window, " + base +
                  "</th><th>tool's entry, the curve's own time / s</th><th>samples in it</th>"
                  "<th>mean / N</th><th>std. dev. / N</th><th>peak-to-peak / N</th>"
                  "<th>levels off? (trend's share of the variance)</th><th class=\"l\">window</th>";
  if (interactive) s += "<th class=\"l noprint\">move the window (" + base + ")</th>";
  s += "</tr>\n";
  auto row = [&](const Curve& c, const std::string& how, const std::string& form) {
    s += "<tr><td class=\"l\"><span class=\"swatch\" style=\"background:" + c.colour + "\"></span>" + html_escape(c.label) +
         "</td><td class=\"window\">" + fmt(c.ax(c.win_start), 2) + " &ndash; " + fmt(c.ax(c.win_end), 2) + "</td><td>" +
         fmt(c.entry, 2) + "</td><td>" + std::to_string(c.win_samples) +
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
    // In the chart's axis; the script turns it into the run's time (x / scale + entry).
    const std::string form = "<form class=\"window\" data-run=\"" + id + "\" data-offset=\"" + fmt(c.entry, 6) +
                             "\" data-scale=\"" + fmt(c.scale, 6) + "\"><input name=\"start_s\" type=\"number\" step=\"any\" value=\"" +
                             fmt(c.ax(c.win_start), 3) + "\" aria-label=\"start of the window of run " + id +
                             "\"> &ndash; <input name=\"end_s\" type=\"number\" step=\"any\" value=\"" + fmt(c.ax(c.win_end), 3) +
                             "\" aria-label=\"end of the window of run " + id + "\"> <button type=\"submit\">set</button> "
                             "<button class=\"reset\" type=\"button\">automatic</button></form>";
    row(c, c.run->summary.steady_manual ? "set by hand" : "MSER-5", form);
  }
  if (v.sim) row(*v.sim, "simulation (" + v.sim->rule + ")", "");
  for (const auto& c : v.sim_replicas) row(c, "another bed (" + c.rule + ")", "");
  s += "</table>\n";
  if (interactive)
    s += "<p class=\"note noprint\">Drag a run's dashed handles on the chart, or type the window on the chart's axis, "
         "to set its steady window by hand; the table, the study summary and /api/summary follow. "
         "&ldquo;automatic&rdquo; goes back to MSER-5. <span id=\"window-status\"></span></p>\n";
  return s;
}

namespace {
std::string depth_href(const std::string& d, XAxis axis, XRange range, const PageOptions& o) {
  std::string q;
  if (axis == XAxis::distance) q += "axis=distance";
  if (range == XRange::full) q += std::string(q.empty() ? "" : "&") + "range=full";
  return href("/report/depth/" + d + (q.empty() ? "" : "?" + q), o);
}

// The axis and range switches: plain links, the page needs no script for them.
std::string depth_switches(const std::string& d, XAxis axis, XRange range, bool can_compare, const PageOptions& o) {
  auto choice = [&](bool on, const std::string& text, const std::string& to, const std::string& cls) {
    return on ? "<b>" + text + "</b>" : "<a class=\"" + cls + "\" href=\"" + to + "\">" + text + "</a>";
  };
  std::string s = "<p class=\"noprint\">x axis: " + choice(axis == XAxis::time, "time", depth_href(d, XAxis::time, range, o), "axis") +
                  " | " + choice(axis == XAxis::distance, "distance", depth_href(d, XAxis::distance, range, o), "axis");
  if (can_compare)
    s += " &nbsp; x range: " +
         choice(range == XRange::compare, "the simulated pass", depth_href(d, axis, XRange::compare, o), "range") + " | " +
         choice(range == XRange::full, "the full field runs", depth_href(d, axis, XRange::full, o), "range");
  return s + "</p>\n";
}

// What the page compares, in a sentence or three: the field mean, the simulated one with the
// signed relative error, and the soil.
std::string depth_figures(const DepthView& v, const PageOptions& o, bool in_document) {
  const auto& si = v.sim_info;
  std::string s = "<p>";
  if (v.stats)
    s += "Field mean of " + std::to_string(v.stats->runs) + " run(s): <b>" + fmt(v.stats->mean, 0) + " N</b> (" +
         (v.stats->runs > 1 ? "std. dev. " + fmt(v.stats->sd, 0) + " N, " + fmt(v.stats->min, 0) + " to " + fmt(v.stats->max, 0) + " N"
                            : std::string("std. dev. n/a: a spread needs two runs")) +
         "). ";
  else
    s += "No complete field run at this depth. ";
  if (si.mean) {
    // Several replicas: the value compared is their mean, with the beds' scatter beside it.
    if (si.replicas.size() > 1)
      s += "Simulated: " + std::to_string(si.replicas.size()) + " replicas, mean <b>" + fmt(*si.mean, 0) + " N</b>, sd " +
           (si.spread_n ? fmt(*si.spread_n, 0) : std::string("&ndash;")) + " N";
    else
      s += "Simulated: <b>" + fmt(*si.mean, 0) + " N</b>";
    if (const auto e = v.stats ? comparison::signed_error_pct(v.stats->mean, *si.mean) : std::nullopt)
      s += ", relative error <span class=\"error\">" + signed_pct(*e) + "</span> ((simulated &minus; field) / field)";
    s += ". ";
  } else {
    s += "Simulation: " + html_escape(sim_state_text(si.job)) + ". ";
  }
  if (v.soil_model) {
    const auto& m = *v.soil_model;
    s += "Soil: the calibrated model <a href=\"" + soil_href(m, o, in_document, false) + "\">" + soil_label_html(m) + "</a>: " +
         (v.role == SimRole::training ? "this is its training depth, where its " + soil_unknown(m) + " was fitted to the field."
                                      : "a held-out prediction, at a depth the model was not fitted to.") +
         " <span class=\"note detail\">(model " + html_escape(m.name) + ")</span>";
  } else if (!si.soil_model.empty()) {
    s += "Soil: model " + html_escape(si.soil_model) + ", which is no longer in the store.";
  } else if (si.job) {
    s += "Soil: preset " + html_escape(si.job->params.preset) + " (Table 1 as printed).";
  }
  return s + "</p>\n";
}

// How far the field runs go past the range shown, on the chart's axis.
double field_end(const DepthView& v) {
  double end = -INFINITY;
  for (const auto& c : v.field)
    if (!c.t.empty()) end = std::max(end, c.ax(c.t.back()));
  return end;
}
}  // namespace

std::string depth_body(store::RunStore&, const DepthView& v, double depth, XAxis axis, const PageOptions& o,
                       bool in_document, XRange range) {
  const auto& si = v.sim_info;
  const std::string d = depth_label(depth);
  const auto compared = compare_range(v);
  const std::string unit = axis == XAxis::time ? " s" : " m";
  std::string s;
  if (!in_document) s += "<h1>Depth " + d + " mm: measured and simulated draft</h1>\n" + depth_switches(d, axis, range, compared.has_value(), o);
  s += depth_figures(v, o, in_document);
  if (!si.error.empty()) s += "<p class=\"err\">Simulated curve not shown: " + html_escape(si.error) + "</p>\n";
  for (const auto& e : v.replica_errors) s += "<p class=\"err\">Not drawn: " + html_escape(e) + "</p>\n";
  const bool interactive = o.interactive && !in_document;
  const std::string id = in_document ? "depth-chart-" + d : "depth-chart";
  if (v.field.empty() && !v.sim) {
    s += "<p>No curve to draw yet.</p>\n";
  } else if (compared && (range == XRange::compare || in_document)) {
    s += depth_chart_svg(v, depth, axis, interactive, id, compared);
    const double end = field_end(v);
    s += "<p class=\"note range\">Shown: " + fmt(compared->first, 2) + " to " + fmt(compared->second, 2) + unit +
         " since entry, the simulated pass in full" +
         (std::isfinite(end) && end > compared->second ? "; the field runs go on to " + fmt(end, 1) + unit : std::string()) + ". " +
         (in_document ? std::string("The full field runs are drawn below.")
                      : "<a class=\"range\" href=\"" + depth_href(d, axis, XRange::full, o) + "\">The full field runs</a>.") +
         "</p>\n";
    // The report file has no server to ask: the full runs are in it, folded.
    if (in_document)
      s += "<details class=\"full-runs\"><summary>The full field runs</summary>\n" +
           depth_chart_svg(v, depth, axis, false, id + "-full", std::nullopt) + "</details>\n";
  } else {
    s += depth_chart_svg(v, depth, axis, interactive, id, std::nullopt);
  }
  s += "<p class=\"note\">Curves are aligned at the tool's entry (the first sample reaching 10 % of the curve's steady "
       "mean)";
  if (axis == XAxis::distance) s += "; distance = time &times; the run's speed set-point";
  s += ". The table's windows are on the chart's axis (since each curve's entry; the entry's own time beside them). Lines "
       "are drawn from the first, lowest, highest and last sample of each pixel column; every number is computed from all "
       "samples.</p>\n";
  s += depth_tables(v, axis, interactive);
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

std::string depth_page(store::RunStore& st, double depth, XAxis axis, const PageOptions& o, XRange range) {
  const auto v = load_depth(st, depth, axis);
  return page("Depth " + depth_label(depth) + " mm", nav(st, o), depth_body(st, v, depth, axis, o, false, range),
              o.interactive && !v.field.empty() ? assets::depth_js : "");
}

}  // namespace furrow::web
