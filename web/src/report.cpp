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
#include "furrow/common/text.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/web/sim_result.hpp"
#include "furrow/web/svg_chart.hpp"

namespace furrow::web {

// ---- HTML ------------------------------------------------------------------------------------

namespace {



// A value for a query string (a soil model's "2.1e+05" would otherwise arrive as a space).
std::string query_value(const std::string& v) { return percent_encoded(v); }

// Links never carry the token: the server keeps it in a cookie (docs/api.md, "Token").
std::string href(const std::string& path, const PageOptions&) { return html_escape(path); }


std::string nav(store::RunStore& st, const PageOptions& o) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  std::string s = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                  href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a>";
  if (!store::SoilModels(st.db()).list().empty()) s += "<a href=\"" + href("/report/soil", o) + "\">Soil model</a>";
  for (double d : study_depths(runs, q.list()))
    s += "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + " mm</a>";
  for (const auto& sw : jobs::Sweeps(st.db()).list())
    s += "<a href=\"" + href("/report/sweep/" + std::to_string(sw.id), o) + "\">" + html_escape(sw.name) + "</a>";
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

// A value of a wide range (strengths, stiffnesses) as m &times; 10<sup>e</sup>.
std::string sci_html(double v, int decimals = 2) {
  if (!(v != 0) || !std::isfinite(v)) return fmt(v, decimals);
  int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  double m = v / std::pow(10.0, e);
  if (std::abs(m) >= 10 - 0.5 * std::pow(10.0, -decimals)) m /= 10, ++e;  // 9.996 rounds up to the next power
  return fmt(m, decimals) + " &times; 10<sup>" + std::to_string(e) + "</sup>";
}

std::string mean_pm(double mean, const std::optional<double>& pm, int dec = 0) {
  return fmt(mean, dec) + (pm ? " &plusmn; " + fmt(*pm, dec) : std::string());
}

// Where a soil model's page is: the served page, or its section of the report document.
std::string soil_href(const store::SoilModel& m, const PageOptions& o, bool in_document, bool only_model) {
  if (in_document) return "#soil";
  return href(only_model ? "/report/soil" : "/report/soil?name=" + query_value(m.name), o);
}

// The role of a row's simulation, in the table: what its agreement with the field means.
std::string role_html(SimRole role, const std::string& model_name) {
  switch (role) {
    case SimRole::training:
      return "training";
    case SimRole::held_out:
      return "held-out prediction";
    case SimRole::as_printed:
      return "Table 1 as printed";
    case SimRole::none:
      break;
  }
  return model_name.empty() ? "&ndash;" : "soil model " + html_escape(model_name) + " (not in the store)";
}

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
         "</a> (bond strength " + sci_html(m.strength_pa) + " Pa, trained at " + depth_label(m.depth_setpoint_mm) + " mm): " +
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

// ---- study summary ---------------------------------------------------------------------------

// Under the summary table: where the tine theory's inputs came from.
std::string tine_note(const std::optional<TineTheory>& t, const PageOptions& o, bool links) {
  if (!t) return "";
  const std::string lab = links ? "<a href=\"" + href("/report/soil", o) + "\">virtual triaxial test</a>" : "virtual triaxial test";
  return " Tine theory: Godwin &amp; Spoor's (1977) narrow-tine draft with the DEM soil's c and &phi;, from the newest " + lab +
         " of " + html_escape(t->soil) + " (record " + std::to_string(t->record_id) + "): c = " + fmt(t->cohesion_kpa, 1) +
         " kPa, &phi; = " + fmt(t->friction_angle_deg, 1) + "&deg;, soil-tool friction &delta; = 2/3 &phi; = " +
         fmt(t->soil_tool_friction_deg, 1) + "&deg;, unit weight &gamma; = " + fmt(t->unit_weight_n_per_m3 / 1000, 2) +
         " kN/m<sup>3</sup> (particle density " + fmt(t->particle_density_kg_per_m3, 0) + " kg/m<sup>3</sup> &times; (1 &minus; the specimen's porosity " +
         fmt(t->porosity, 3) + ") &times; g), a " + fmt(1000 * t->width_m, 0) + " mm point at " + fmt(t->rake_deg, 0) +
         "&deg; rake, at each depth's field speed (1 m/s without runs).";
}

std::string summary_table(const StudySummary& sum, const PageOptions& o, bool links) {
  const auto& ap = sum.asabe;
  const auto& tine = sum.tine;
  std::string s = "<table class=\"summary\"><tr><th>depth / mm</th><th>field runs</th><th>field mean &plusmn; std. dev. / N</th>"
                  "<th>field range of run means / N</th><th>simulated mean &plusmn; spread / N (replicas)</th>"
                  "<th>relative error / %</th><th class=\"l\">simulation's soil</th><th>field fluctuation, peak-to-peak / N</th>"
                  "<th>simulated fluctuation, peak-to-peak / N</th><th>ASABE D497 (" +
                  html_escape(ap.texture) + ") / N</th>" +
                  (tine ? "<th class=\"tine\">tine theory (Godwin &amp; Spoor) / N</th>" : "") + "</tr>\n";
  auto n = [](const std::optional<double>& v, int dec) { return v ? fmt(*v, dec) : std::string("&ndash;"); };
  bool any_rising = false, any_soil = false, any_replicas = false;
  for (std::size_t i = 0; i < sum.depths.size(); ++i) {
    const auto& e = sum.depths[i];
    const double d = e.depth_setpoint_mm;
    const auto& f = e.field;
    const auto& sim = e.sim;
    s += "<tr><td>" + (links ? "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + "</a>"
                             : "<a href=\"#depth-" + depth_label(d) + "\">" + depth_label(d) + "</a>") +
         "</td>";
    s += "<td>" + (f ? std::to_string(f->runs) : std::string("0")) + "</td>";
    s += "<td>" + (f ? mean_pm(f->mean, f->sd) : std::string("&ndash;")) + "</td>";
    s += "<td>" + (f ? fmt(f->min, 0) + " &ndash; " + fmt(f->max, 0) : std::string("&ndash;")) + "</td>";
    // levels_off is null until the job is done, so only a done curve that rises is marked.
    const bool rising = sim.job && sim.rising();
    any_rising = any_rising || rising;
    const int reps = sim.replica_count();
    any_replicas = any_replicas || (sim.job && reps > 1);
    std::string simtxt;
    if (!sim.job) simtxt = "no job";
    else if (sim.mean) {
      simtxt = mean_pm(*sim.mean, sim.spread_n);
      if (reps > 1) simtxt += " (" + std::to_string(reps) + " replicas)";
      if (rising) {
        // With replicas the trend is the first bed's; the mark is that some bed still rises.
        simtxt += reps > 1 ? std::string(" <span class=\"rising\">&dagger; not every replica levels off</span>")
                           : " <span class=\"rising\">&dagger; does not level off: rises " + n(sim.trend_n, 0) +
                                 " N across its window</span>";
      }
    }
    else simtxt = html_escape(jobs::job_state_name(sim.job->state)) +
                  (sim.job->state == jobs::JobState::running ? " (" + fmt(100.0 * sim.job->progress, 0) + " %)" : std::string()) +
                  (reps > 1 ? ", " + std::to_string(reps) + " replicas" : std::string());
    s += "<td>" + simtxt + "</td>";
    s += "<td>" + n(e.relative_error_pct, 2) + (rising ? " &dagger;" : "") + "</td>";
    const store::SoilModel* m = sum.model_named(sim.soil_model);
    any_soil = any_soil || !sim.soil_model.empty();
    std::string role = role_html(e.role, sim.soil_model);
    // The report document holds the study's model only.
    if (m && (links || m == sum.soil_model()))
      role = "<a href=\"" + soil_href(*m, o, !links, m == sum.soil_model()) + "\">" + role + "</a>";
    s += "<td class=\"l\">" + role + "</td>";
    s += "<td>" + n(f ? std::optional(f->p2p) : std::nullopt, 0) + "</td>";
    s += "<td>" + n(sim.job ? sim.p2p : std::nullopt, 0) + "</td>";
    s += "<td>" + fmt(e.asabe_n, 0) + " (" + fmt(e.asabe_low_n, 0) + " &ndash; " + fmt(e.asabe_high_n, 0) + ")</td>";
    if (tine) s += "<td class=\"tine\">" + (i < tine->depths.size() ? fmt(tine->depths[i].draft_n, 0) : std::string("&ndash;")) + "</td>";
    s += "</tr>\n";
  }
  s += "</table>\n";
  s += "<p class=\"note\">Field mean: the mean of the complete runs' steady-state means (each over its steady window, "
       "MSER-5 or set by hand); std. dev. and range are over those run means. " +
       std::string(any_replicas ? "Simulated with replicas: the same pass on other arrangements of the bed; the mean of their steady "
                                  "means &plusmn; their sample standard deviation, and the relative error is of that mean "
                                  "(the fluctuation is the first replica's). "
                                : "") +
       "Relative error = |field &minus; simulated| / field. " +
       std::string(any_soil ? "Soil: at the <i>training</i> depth the calibrated bond strength was chosen so that the "
                              "simulated draft meets the field mean there, so its agreement is by construction; a "
                              "<i>held-out prediction</i> is a depth the model was not fitted to, and tests it. "
                              "&ldquo;Table 1 as printed&rdquo;: a printed preset, no calibration. "
                            : "") +
       std::string(any_rising ? "&dagger; The simulated curve does not level off: a straight-line rise makes a quarter "
                                "or more of the variance of its MSER-5 window, so its mean is that of a curve still "
                                "rising, not a steady value, and the relative error compares the field with a point on "
                                "that rise. "
                              : "") +
       "Fluctuation: the peak-to-peak draft within the steady window (field: mean over the runs). ASABE D497: "
       "D = F<sub>i</sub> (A + B S + C S<sup>2</sup>) W T with A = " +
       fmt(ap.a, 3) + ", B = " + fmt(ap.b, 3) + ", C = " + fmt(ap.c, 3) + ", F<sub>i</sub> = " + fmt(ap.texture_factor(), 2) +
       ", W = " + std::to_string(ap.tools) + " tool(s), S in km/h, T in cm, range &plusmn;" + fmt(ap.range_pct, 0) +
       " %." + tine_note(tine, o, links) + "</p>\n";
  return s;
}

std::string summary_chart(const StudySummary& sum, const std::string& id) {
  const AsabeParams& asabe = sum.asabe;
  const auto& tine = sum.tine;
  SvgChart ch(960, 440);
  ch.id(id);
  ch.caption(tine ? "Draft against depth: field, simulation, ASABE D497 and tine theory"
                  : "Draft against depth: field, simulation and ASABE D497");
  ch.x_label("depth set-point / mm");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  // One series per kind of simulated value: Table 1 as printed, the calibrated soil at its
  // training depth and at held-out depths (filled and hollow), and curves that do not level off.
  struct Series {
    std::vector<double> x, y, lo, hi;
    bool bars = false;  // some point has a replicas' spread
    void add(double d, double m, const std::optional<double>& sd) {
      x.push_back(d), y.push_back(m);
      lo.push_back(sd ? m - *sd : m), hi.push_back(sd ? m + *sd : m);
      bars = bars || sd.has_value();
    }
  } printed, training, held_out, rising;
  std::vector<double> fx, fy, flo, fhi, depths;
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
      Series& to = e.sim.rising()                 ? rising
                   : e.role == SimRole::training ? training
                   : e.role == SimRole::held_out ? held_out
                                                 : printed;
      to.add(d, *e.sim.mean, e.sim.spread_n);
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
  if (tine && !tine->depths.empty()) {
    // Over the chart's depths at the rows' mean speed; the table and the API give each depth's
    // value at its own speed.
    double v = 0;
    for (const auto& d : tine->depths) v += d.speed_mps;
    v /= double(tine->depths.size());
    std::vector<double> tx, ty;
    try {
      for (const double d : ax) ty.push_back(tine->draft_n(d, v)), tx.push_back(d);
    } catch (const std::invalid_argument&) {
      tx.clear(), ty.clear();
    }
    ch.line("tine theory (Godwin & Spoor) with the DEM soil's c and phi (c " + fmt(tine->cohesion_kpa, 1) + " kPa, phi " +
                fmt(tine->friction_angle_deg, 1) + " deg)",
            kTineColour, tx, ty, 1.8);
  }
  auto draw = [&](const Series& se, const std::string& legend, const char* colour, bool hollow) {
    const std::string bars = se.bars ? ", bars: sd of the replicas" : "";
    ch.points(legend + bars, colour, se.x, se.y, se.bars ? se.lo : std::vector<double>{},
              se.bars ? se.hi : std::vector<double>{}, true, hollow);
  };
  const bool soil = !training.x.empty() || !held_out.x.empty();
  if (!printed.x.empty() || (rising.x.empty() && !soil))
    draw(printed, soil ? "simulated mean, Table 1 as printed" : "simulated mean", kSimColour, false);
  if (!training.x.empty()) draw(training, "simulated, calibrated soil at its training depth", kSoilColour, false);
  if (!held_out.x.empty()) draw(held_out, "simulated, calibrated soil: held-out prediction", kSoilColour, true);
  if (!rising.x.empty()) draw(rising, "simulated, does not level off: the mean of its MSER-5 window", kRisingSimColour, false);
  // The field last, on top: a simulated square close to it must not hide it.
  ch.points("field mean, bars: range of the run means", "#1f77b4", fx, fy, flo, fhi, false);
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
  s += " <button type=\"submit\">draw</button></form>\n";
  return s;
}

// ---- soil model ------------------------------------------------------------------------------

std::string sci_or_dash(const std::optional<double>& v) { return v ? sci_html(*v) : std::string("&ndash;"); }

std::string soil_chart(const SoilView& v, const std::string& id) {
  const auto& m = v.model;
  SvgChart ch(440, 400);
  ch.id(id);
  ch.caption("Simulated steady draft at " + depth_label(m.depth_setpoint_mm) + " mm against the bond strength tried");
  ch.x_label("bond strength, normal = shear / Pa (log scale)");
  ch.y_label("simulated draft / N");
  ch.x_log(true);  // the search steps on a log scale, and the draft is near a power law in it
  double smin = m.strength_pa, smax = m.strength_pa;
  for (const auto& t : v.trials) smin = std::min(smin, t.strength_pa), smax = std::max(smax, t.strength_pa);
  if (!(smin > 0)) smin = smax = 1e5;
  const double xlo = smin / 2, xhi = smax * 2;
  ch.x_range(xlo, xhi);
  if (const auto tol = number_at(m.calibration, {"settings", "relative_tolerance"}); tol && *tol > 0)
    ch.area("within " + fmt(100 * *tol, 0) + " % of the target", kSoilColour, {xlo, xhi},
            {m.target_n * (1 - *tol), m.target_n * (1 - *tol)}, {m.target_n * (1 + *tol), m.target_n * (1 + *tol)}, 0.10);
  ch.line("target: the field mean at " + depth_label(m.depth_setpoint_mm) + " mm, " + fmt(m.target_n, 0) + " N", kAverageColour,
          {xlo, xhi}, {m.target_n, m.target_n}, 1.5, true);
  // The trials in order of strength, joined, so the draft's rise with the strength shows.
  auto sorted = v.trials;
  std::sort(sorted.begin(), sorted.end(), [](const SoilTrial& a, const SoilTrial& b) { return a.strength_pa < b.strength_pa; });
  std::vector<double> lx, ly;
  for (const auto& t : sorted) lx.push_back(t.strength_pa), ly.push_back(t.mean_n);
  ch.line("", kSoilColour, lx, ly, 1.0);
  std::vector<double> px, py, plo, phi, rx, ry, cx, cy, clo, chi;
  for (const auto& t : v.trials) {
    const double e = t.sem_n.value_or(0);
    const bool chosen = t.strength_pa == m.strength_pa;
    auto& x = chosen ? cx : t.levels_off.value_or(true) ? px : rx;
    auto& y = chosen ? cy : t.levels_off.value_or(true) ? py : ry;
    x.push_back(t.strength_pa), y.push_back(t.mean_n);
    if (chosen) clo.push_back(t.mean_n - e), chi.push_back(t.mean_n + e);
    else if (&x == &px) plo.push_back(t.mean_n - e), phi.push_back(t.mean_n + e);
  }
  if (!px.empty()) ch.points("trial, bars: standard error of its mean", kSoilColour, px, py, plo, phi);
  if (!rx.empty()) ch.points("trial that does not level off", kRisingSimColour, rx, ry);
  if (!cx.empty()) ch.points("the strength chosen", kSimColour, cx, cy, clo, chi, true);
  return ch.render();
}

// The bond this model has beside Table 1's, and the contact it keeps from its base preset.
std::string soil_parameters(const store::SoilModel& m) {
  const auto& bed = m.preset.is_object() && m.preset.contains("bed") ? m.preset["bed"] : nlohmann::json::object();
  const auto bond = [&](const char* k) { return number_at(bed, {"bond", k}); };
  const auto contact = [&](const char* k) { return number_at(bed, {"soil_contact", k}); };
  const bool by_contact = bed.contains("bond") && bed["bond"].is_object() && bed["bond"].value("stiffness_rule", "") == "contact";
  std::string stiff_n = sci_or_dash(bond("normal_stiffness_pa_per_m")), stiff_s = sci_or_dash(bond("shear_stiffness_pa_per_m"));
  if (by_contact) {
    // k-bar = k / A over the bed's bond areas: A = pi (lambda min(R1, R2))^2, from pairs of the
    // largest spheres to pairs with a smallest one.
    const auto r_min = number_at(bed, {"radius_min_m"}), ratio = number_at(bed, {"radius_ratio"});
    const double lambda = bond("radius_multiplier").value_or(1.0);
    auto per_area = [&](const std::optional<double>& k) {
      std::string t = "k / A";
      if (!k || !r_min || !ratio || !(*r_min > 0)) return t;
      constexpr double pi = 3.14159265358979323846;
      const double a_small = pi * std::pow(lambda * *r_min, 2), a_large = pi * std::pow(lambda * *r_min * *ratio, 2);
      return t + ":<br>" + sci_html(*k / a_large) + " &ndash; " + sci_html(*k / a_small);
    };
    stiff_n = per_area(contact("normal_stiffness_n_per_m"));
    stiff_s = per_area(contact("shear_stiffness_n_per_m"));
  }
  using T1 = Table1Bond;
  std::string s = "<table class=\"soil-params\"><tr><th class=\"l\">the bed's bond</th><th>this model</th>"
                  "<th>Table 1 as printed</th></tr>\n";
  s += "<tr><td class=\"l\">stiffness rule</td><td class=\"l\">" +
       std::string(by_contact ? "as stiff as the pair's contact:<br>k&#772;<sub>n</sub> = k<sub>n</sub> / A, "
                                "k&#772;<sub>s</sub> = k<sub>s</sub> / A"
                              : "given") +
       "</td><td class=\"l\">given</td></tr>\n";
  s += "<tr><td class=\"l\">normal stiffness k&#772;<sub>n</sub> / (Pa/m)</td><td>" + stiff_n + "</td><td>" +
       sci_html(T1::normal_stiffness_pa_per_m) + "</td></tr>\n";
  s += "<tr><td class=\"l\">shear stiffness k&#772;<sub>s</sub> / (Pa/m)</td><td>" + stiff_s + "</td><td>" +
       sci_html(T1::shear_stiffness_pa_per_m) + "</td></tr>\n";
  s += "<tr><td class=\"l\">normal strength &sigma;<sub>c</sub> / Pa</td><td><b>" + sci_or_dash(bond("normal_strength_pa")) +
       "</b></td><td>" + sci_html(T1::normal_strength_pa) + "</td></tr>\n";
  s += "<tr><td class=\"l\">shear strength &tau;<sub>c</sub> / Pa</td><td><b>" + sci_or_dash(bond("shear_strength_pa")) +
       "</b></td><td>" + sci_html(T1::shear_strength_pa) + "</td></tr>\n";
  s += "<tr><td class=\"l\">bond radius multiplier &lambda;</td><td>" + num_or_dash(bond("radius_multiplier"), 2) +
       "</td><td>&ndash;</td></tr>\n";
  s += "<tr><td class=\"l\">rest before bonding / s</td><td>" + num_or_dash(number_at(m.preset, {"rest_before_bonding_s"}), 3) +
       "</td><td>&ndash;</td></tr>\n</table>\n";
  s += "<table class=\"soil-contact\"><tr><th class=\"l\">the soil's contact</th><th>preset " + html_escape(m.base_preset) +
       "'s</th></tr>\n";
  s += "<tr><td class=\"l\">normal stiffness k<sub>n</sub> / (N/m)</td><td>" + sci_or_dash(contact("normal_stiffness_n_per_m")) +
       "</td></tr>\n";
  s += "<tr><td class=\"l\">shear stiffness k<sub>s</sub> / (N/m)</td><td>" + sci_or_dash(contact("shear_stiffness_n_per_m")) +
       "</td></tr>\n";
  s += "<tr><td class=\"l\">friction</td><td>" + num_or_dash(contact("friction"), 2) + "</td></tr>\n";
  s += "<tr><td class=\"l\">damping ratio, normal / shear</td><td>" + num_or_dash(contact("damping_ratio_normal"), 2) + " / " +
       num_or_dash(contact("damping_ratio_shear"), 2) + "</td></tr>\n</table>\n";
  s += "<p class=\"note\">The calibration changes only the bond; the contact is the base preset's (Table 1's for the "
       "printed presets).</p>\n";
  return s;
}

// ---- the soil in the laboratory --------------------------------------------------------------

// Deviator stress against axial strain, one line per confining pressure.
std::string lab_q_chart(const TriaxialView& v, const std::string& id) {
  SvgChart ch(470, 360);
  ch.id(id);
  ch.caption("Triaxial test of " + v.record.soil + ": deviator stress against axial strain");
  ch.x_label("axial strain / %");
  ch.y_label("deviator stress q / kPa");
  ch.y_from_zero(true);
  for (std::size_t k = 0; k < v.curves.size(); ++k) {
    const auto& c = v.curves[k];
    std::vector<double> e;
    for (const double x : c.axial_strain) e.push_back(100 * x);
    double peak = 0;
    for (const double q : c.deviator_kpa) peak = std::max(peak, q);
    ch.line("sigma3 " + fmt(c.confining_kpa, 0) + " kPa: peak q " + fmt(peak, 1) + " kPa",
            kRunColours[k % std::size(kRunColours)], e, c.deviator_kpa, 1.4);
  }
  return ch.render();
}

// The Mohr circles at the peaks (centre sigma3 + q/2, radius q/2), with the fitted envelope
// tau = c + sigma tan(phi) dashed.
std::string lab_mohr_chart(const TriaxialView& v, const std::string& id) {
  constexpr double pi = 3.14159265358979323846;
  SvgChart ch(470, 360);
  ch.id(id);
  ch.caption("Triaxial test of " + v.record.soil + ": Mohr circles at the peaks" +
             (v.fit ? " and the Mohr-Coulomb envelope" : ""));
  ch.x_label("normal stress / kPa");
  ch.y_label("shear stress / kPa");
  ch.y_from_zero(true);
  double s1_max = 0;
  for (std::size_t k = 0; k < v.tests.size(); ++k) {
    const auto& t = v.tests[k];
    const double centre = t.confining_kpa + 0.5 * t.peak_deviator_kpa, radius = 0.5 * t.peak_deviator_kpa;
    std::vector<double> cx, cy;
    for (int i = 0; i <= 90; ++i) {
      const double a = pi * i / 90.0;
      cx.push_back(centre - radius * std::cos(a));
      cy.push_back(radius * std::sin(a));
    }
    ch.line("sigma3 " + fmt(t.confining_kpa, 0) + " kPa", kRunColours[k % std::size(kRunColours)], cx, cy, 1.2);
    s1_max = std::max(s1_max, t.confining_kpa + t.peak_deviator_kpa);
  }
  if (!(s1_max > 0)) s1_max = 100;
  if (v.fit) {
    const double tn = std::tan(v.fit->friction_angle_deg * pi / 180);
    ch.line("envelope: c " + fmt(v.fit->cohesion_kpa, 1) + " kPa, phi " + fmt(v.fit->friction_angle_deg, 1) + " deg",
            kAverageColour, {0, s1_max}, {v.fit->cohesion_kpa, v.fit->cohesion_kpa + tn * s1_max}, 1.6, true);
  }
  ch.x_range(0, s1_max * 1.05);
  return ch.render();
}

// c and phi of a record, for the comparison table: "107.4 &plusmn; 1.2" and "23.6".
std::string lab_c(const TriaxialView* v) {
  if (!v) return "no test";
  if (!v->fit) return "&ndash; (one pressure)";
  return fmt(v->fit->cohesion_kpa, 1) + (v->fit->cohesion_se_kpa ? " &plusmn; " + fmt(*v->fit->cohesion_se_kpa, 1) : std::string());
}
std::string lab_phi(const TriaxialView* v) { return v && v->fit ? fmt(v->fit->friction_angle_deg, 1) : "&ndash;"; }

// One soil's newest triaxial record: its fit, specimen, peaks and charts; or the command that
// makes one.
std::string lab_record(const TriaxialView* v, const std::string& title, const std::string& command, const std::string& h,
                       const std::string& id) {
  std::string s = "<" + h + ">" + title + "</" + h + ">\n";
  if (!v) {
    s += "<p class=\"lab-none\">No triaxial test of this soil in the store yet: <code>" + html_escape(command) +
         "</code> makes one.</p>\n";
    return s;
  }
  const auto pct = [](const std::optional<double>& x, int dec) { return x ? fmt(100 * *x, dec) : std::string("&ndash;"); };
  s += "<p class=\"lab-fit\">";
  if (v->fit) {
    const auto& f = *v->fit;
    s += "Mohr-Coulomb from the peaks: c = <b class=\"lab-c\">" + fmt(f.cohesion_kpa, 1) + " kPa</b>" +
         (f.cohesion_se_kpa ? " (standard error " + fmt(*f.cohesion_se_kpa, 1) + " kPa)" : std::string()) +
         ", &phi; = <b class=\"lab-phi\">" + fmt(f.friction_angle_deg, 1) + "&deg;</b>; fit residual " +
         num_or_dash(f.residual_kpa, 2) + " kPa (root mean square misfit of &sigma;<sub>1</sub> at failure) over " +
         std::to_string(f.points) + " confining pressures. ";
  } else {
    s += "One confining pressure: no Mohr-Coulomb fit (one circle cannot separate c from &phi;). ";
  }
  s += "Specimen: " + num_or_dash(v->spheres, 0) + " spheres, " + num_or_dash(v->bonds, 0) + " bonds, porosity " +
       num_or_dash(v->porosity, 3) + " (interior" + (v->bulk_porosity ? "; " + fmt(*v->bulk_porosity, 3) + " the whole cell" : std::string()) +
       "). Record " + std::to_string(v->record.id) + ", " + html_escape(v->record.created_at) +
       (v->record.h5_path.empty() ? std::string() : ", curves in " + html_escape(v->record.h5_path)) + ".</p>\n";
  s += "<table class=\"lab-peaks\"><tr><th>&sigma;<sub>3</sub> / kPa</th><th>peak q / kPa</th>"
       "<th>&sigma;<sub>1</sub> at the peak / kPa</th><th>axial strain at the peak / %</th><th>residual q / kPa</th>"
       "<th>volumetric strain at the end / % (compression +)</th><th>bonds broken</th><th>servo error, max / %</th></tr>\n";
  for (const auto& t : v->tests)
    s += "<tr class=\"lab-peak\"><td>" + fmt(t.confining_kpa, 1) + "</td><td>" + fmt(t.peak_deviator_kpa, 1) + "</td><td>" +
         fmt(t.confining_kpa + t.peak_deviator_kpa, 1) + "</td><td>" + pct(t.axial_strain_at_peak, 1) + "</td><td>" +
         num_or_dash(t.residual_deviator_kpa, 1) + "</td><td>" + pct(t.final_volumetric_strain, 2) + "</td><td>" +
         num_or_dash(t.bonds_broken, 0) + "</td><td>" + pct(t.servo_max_error, 2) + "</td></tr>\n";
  s += "</table>\n";
  s += "<div class=\"side\">";
  s += v->curves.empty() ? "<p class=\"note\">The record holds no curves.</p>" : lab_q_chart(*v, "lab-q-" + id);
  s += v->tests.empty() ? std::string() : lab_mohr_chart(*v, "lab-mohr-" + id);
  s += "</div>\n";
  return s;
}

// The calibrated soil and its base preset as printed, each as its newest virtual triaxial test
// reads it, beside what is known of the study's soil.
std::string lab_section(const SoilView& v, bool in_document) {
  const auto& m = v.model;
  const std::string h = in_document ? "h3" : "h2", h2 = in_document ? "h4" : "h3", doc = in_document ? "-doc" : "";
  const TriaxialView* lm = v.lab_model ? &*v.lab_model : nullptr;
  const TriaxialView* lb = v.lab_base ? &*v.lab_base : nullptr;
  std::string s = "<" + h + " id=\"lab" + doc + "\">The soil in the laboratory</" + h + ">\n";
  s += "<p>The DEM soil in a virtual triaxial cell (<code>furrow soiltest triaxial</code>): a specimen of the bed's spheres, "
       "contacts and bonds, compressed at constant confining pressure &sigma;<sub>3</sub>; Mohr-Coulomb c and &phi; are "
       "fitted to the peaks. The newest test of the calibrated model and of its base preset as printed:</p>\n";
  s += "<table class=\"lab-compare\"><tr><th class=\"l\">soil</th><th>c / kPa</th><th>&phi; / deg</th><th class=\"l\">from</th></tr>\n";
  auto row = [&](const std::string& name, const TriaxialView* r, const std::string& from) {
    s += "<tr><td class=\"l\">" + name + "</td><td>" + lab_c(r) + "</td><td>" + lab_phi(r) + "</td><td class=\"l\">" +
         (r ? from + ", record " + std::to_string(r->record.id) : std::string("&ndash;")) + "</td></tr>\n";
  };
  row("calibrated model " + html_escape(m.name), lm, "DEM, virtual triaxial");
  row("preset " + html_escape(m.base_preset) + " as printed", lb, "DEM, virtual triaxial");
  s += "<tr class=\"lab-range\"><td class=\"l\">the study's soil: a loam or clay loam at 19 % moisture</td><td>about 10 &ndash; 40</td>"
       "<td>about 25 &ndash; 35</td><td class=\"l\">the documented range for such soils</td></tr>\n";
  s += "<tr class=\"lab-range\"><td class=\"l\">a measured clay at bulk density 1.55 g/cm<sup>3</sup></td><td>30</td><td>36</td>"
       "<td class=\"l\">Horn &amp; Fleige 2003</td></tr>\n</table>\n";
  s += "<p class=\"note lab-documented\">For comparison, the study's soil: a loam or clay loam at 19 % moisture: c about "
       "10-40 kPa, phi about 25-35 deg; a measured clay at bulk density 1.55 g/cm3: c = 30 kPa, phi = 36 deg (Horn &amp; "
       "Fleige 2003).</p>\n";
  s += lab_record(lm, "Calibrated model " + html_escape(m.name),
                  "furrow soiltest triaxial --preset " + (m.preset_path.empty() ? std::string("FILE") : m.preset_path) + " --db " +
                      (v.db_path.empty() ? std::string("DB") : v.db_path) + " --soil " + m.name,
                  h2, "model" + doc);
  s += lab_record(lb, "Preset " + html_escape(m.base_preset) + " as printed",
                  "furrow soiltest triaxial --preset " + m.base_preset + " --db " + (v.db_path.empty() ? std::string("DB") : v.db_path) +
                      " --soil " + m.base_preset,
                  h2, "base" + doc);
  return s;
}

std::string soil_body(const SoilView& v, const PageOptions& o, bool in_document) {
  const auto& m = v.model;
  const std::string h = in_document ? "h3" : "h2";
  const std::string train = depth_label(m.depth_setpoint_mm);
  auto depth_link = [&](double d) {
    const std::string l = depth_label(d);
    return "<a href=\"" + (in_document ? "#depth-" + l : href("/report/depth/" + l, o)) + "\">" + l + " mm</a>";
  };
  const std::string stop = m.calibration.is_object() ? m.calibration.value("stop_reason", "") : "";
  std::string s;
  if (!in_document) s += "<h1>Soil model " + html_escape(m.name) + "</h1>\n";
  s += "<p>The cemented soil calibrated on preset <b>" + html_escape(m.base_preset) + "</b> against the field at " +
       depth_link(m.depth_setpoint_mm) + ": bond strength (normal = shear) <b class=\"strength\">" + sci_html(m.strength_pa) +
       " Pa</b>, the one unknown; everything else is the preset's. " +
       (m.converged ? std::string("The search converged")
                    : std::string("<span class=\"err\">The search did not converge</span>: the model holds the closest trial")) +
       (stop.empty() ? "." : " (" + html_escape(stop) + ").") + "</p>\n";

  s += "<div class=\"side\">" + soil_chart(v, in_document ? "soil-chart-doc" : "soil-chart") + "<div>" + soil_parameters(m) +
       "</div></div>\n";

  s += "<" + h + ">Where it came from</" + h + ">\n<table class=\"provenance\">";
  auto prow = [&](const std::string& k, const std::string& val) {
    s += "<tr><th class=\"l\">" + k + "</th><td class=\"l\">" + val + "</td></tr>\n";
  };
  prow("training depth", depth_link(m.depth_setpoint_mm) + " at " + fmt(m.speed_setpoint_mps, 2) + " m/s");
  const auto field_sd = number_at(m.calibration, {"field_sd_n"});
  prow("target", fmt(m.target_n, 0) + " N, the field mean there" +
                     (field_sd ? " (std. dev. of the run means " + fmt(*field_sd, 0) + " N)" : std::string()));
  std::string ids;
  for (auto id : m.run_ids) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
  if (!in_document && !ids.empty()) ids = "<a href=\"" + href("/report/runs?depth_mm=" + train, o) + "\">" + ids + "</a>";
  prow("field runs", ids.empty() ? "&ndash;" : ids);
  if (const auto r = number_at(m.calibration, {"replicas"})) prow("replicas per trial", fmt(*r, 0) + " (bed arrangements: seed + k/2, mirrored for odd k)");
  const auto first = number_at(m.calibration, {"settings", "first_strength_pa"});
  const auto lo = number_at(m.calibration, {"settings", "strength_min_pa"});
  const auto hi = number_at(m.calibration, {"settings", "strength_max_pa"});
  const auto tol = number_at(m.calibration, {"settings", "relative_tolerance"});
  const auto most = number_at(m.calibration, {"settings", "max_trials"});
  if (first || lo || hi)
    prow("search", "from " + sci_or_dash(first) + " Pa within " + sci_or_dash(lo) + " &ndash; " + sci_or_dash(hi) +
                       " Pa, at most " + num_or_dash(most, 0) + " trials; done within max(2 s.e.m., " +
                       (tol ? fmt(100 * *tol, 0) : std::string("&ndash;")) + " % of the target)");
  prow("converged", m.converged ? "yes" : "no");
  prow("stop reason", stop.empty() ? "&ndash;" : html_escape(stop));
  prow("created", html_escape(m.created_at));
  prow("preset file", html_escape(m.preset_path));
  s += "</table>\n";

  s += "<" + h + ">Trials</" + h + ">\n<table class=\"trials\"><tr><th>trial</th><th>bond strength / Pa</th>"
       "<th>simulated mean &plusmn; s.e.m. / N</th><th>std. dev. of the replicas / N (replicas)</th>"
       "<th>off the target / %</th><th>levels off?</th><th>wall time / s</th></tr>\n";
  for (std::size_t k = 0; k < v.trials.size(); ++k) {
    const auto& t = v.trials[k];
    const bool chosen = t.strength_pa == m.strength_pa;
    s += std::string("<tr class=\"trial") + (chosen ? " chosen" : "") + "\"><td>" + std::to_string(k + 1) +
         (chosen ? " (chosen)" : "") + "</td><td>" + sci_html(t.strength_pa) + "</td><td>" + mean_pm(t.mean_n, t.sem_n) +
         "</td><td>" + (t.replicas > 1 && t.spread_n ? fmt(*t.spread_n, 0) : std::string("&ndash;")) + " (" +
         std::to_string(t.replicas) + ")</td><td>" +
         (m.target_n != 0 ? fmt(100.0 * (t.mean_n - m.target_n) / m.target_n, 1) : std::string("&ndash;")) + "</td><td>" +
         (t.levels_off ? (*t.levels_off ? "yes" : "<b>no</b>") : "&ndash;") + "</td><td>" + num_or_dash(t.wall_time_s, 0) +
         "</td></tr>\n";
  }
  s += "</table>\n";
  if (v.trials.empty()) s += "<p>The model's record holds no trials.</p>\n";

  // The study's rows this model was simulated at: the training depth, and the predictions.
  std::string used;
  for (const auto& e : v.summary.depths) {
    if (e.sim.soil_model != m.name) continue;
    const auto& f = e.field;
    used += "<tr><td>" + depth_link(e.depth_setpoint_mm) + "</td><td class=\"l\">" +
            (e.role == SimRole::training ? "training" : "held-out prediction") + "</td><td>" +
            (f ? mean_pm(f->mean, f->sd) : std::string("&ndash;")) + "</td><td>" +
            (e.sim.mean ? mean_pm(*e.sim.mean, e.sim.spread_n) + " (" + std::to_string(e.sim.replica_count()) + ")"
                        : html_escape(sim_state_text(e.sim.job))) +
            "</td><td>" + num_or_dash(e.relative_error_pct, 2) + "</td></tr>\n";
  }
  s += "<" + h + ">Simulated with it</" + h + ">\n";
  if (used.empty()) {
    s += "<p>No depth shown in the study summary has been simulated with this model yet.</p>\n";
  } else {
    s += "<table class=\"used\"><tr><th>depth</th><th class=\"l\">role</th><th>field mean &plusmn; std. dev. / N</th>"
         "<th>simulated mean &plusmn; spread / N (replicas)</th><th>relative error / %</th></tr>\n" +
         used + "</table>\n<p class=\"note\">At the training depth the agreement is by construction; the held-out depths "
                "test the model.</p>\n";
  }
  s += lab_section(v, in_document);
  if (!in_document && v.all.size() > 1) {
    s += "<p class=\"note\">Soil models in this store:";
    for (const auto& other : v.all)
      s += " " + (other.name == m.name ? "<b>" + html_escape(other.name) + "</b>"
                                       : "<a href=\"" + href("/report/soil?name=" + query_value(other.name), o) + "\">" +
                                             html_escape(other.name) + "</a>") +
           " (" + depth_label(other.depth_setpoint_mm) + " mm, " + html_escape(other.created_at) + ")";
    s += ".</p>\n";
  }
  return s;
}

// The summary's line on the soil: the model its simulations ran (else the newest calibrated),
// with a link to its page; nothing without a model.
std::string soil_line(store::RunStore& st, const StudySummary& sum, const PageOptions& o, bool in_document) {
  std::optional<store::SoilModel> newest;
  const store::SoilModel* m = sum.soil_model();
  if (!m) {
    auto all = store::SoilModels(st.db()).list();
    if (all.empty()) return "";
    newest = std::move(all.back());
    m = &*newest;
  }
  return std::string("<p class=\"soil\">") + (sum.soil_model() ? "Soil: the calibrated model " : "Calibrated, not yet simulated: ") +
         "<a href=\"" + (in_document ? std::string("#soil") : href("/report/soil", o)) + "\">" + html_escape(m->name) +
         "</a>, bond strength " + sci_html(m->strength_pa) + " Pa, trained at " + depth_label(m->depth_setpoint_mm) +
         " mm on " + fmt(m->target_n, 0) + " N" + (m->converged ? "" : " (the search did not converge)") + ".</p>\n";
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
  s += soil_line(st, sum, o, false);
  s += summary_table(sum, o, true);
  s += summary_chart(sum, "summary-chart");
  s += asabe_form(asabe, o);
  s += "<p class=\"noprint\">The table as <a href=\"" + href("/api/summary?format=csv", o) + "\">CSV</a> or <a href=\"" +
       href("/api/summary", o) + "\">JSON</a>.</p>\n";
  return page("Study summary", nav(st, o), s);
}

std::string soil_page(store::RunStore& st, const std::optional<std::string>& name, const PageOptions& o) {
  const auto v = load_soil(st, name);
  return page("Soil model " + v.model.name, nav(st, o), soil_body(v, o, false));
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
  // The soil model follows the summary: the study's (the newest its jobs ran), else the newest
  // calibrated, as on /report/soil.
  std::optional<SoilView> soil;
  if (!store::SoilModels(st.db()).list().empty()) soil = load_soil(st, std::nullopt);
  if (soil) s += ", <a href=\"#soil\">soil model</a>";
  s += ".</p>\n<h2 id=\"summary\">Study summary</h2>\n";
  if (sum.depths.empty()) s += "<p>No runs or simulations.</p>\n";
  s += soil_line(st, sum, o, true);
  s += summary_table(sum, o, false);
  s += summary_chart(sum, "summary-chart");
  if (soil) s += "<h2 id=\"soil\">Soil model " + html_escape(soil->model.name) + "</h2>\n" + soil_body(*soil, o, true);
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    s += "<h2 id=\"depth-" + depth_label(d) + "\">Depth " + depth_label(d) + " mm</h2>\n";
    s += depth_body(st, load_depth(st, d, axis), d, axis, o, true);
  }
  return page("Report", "", s);
}

}  // namespace furrow::web

// ---- sweeps ----------------------------------------------------------------------------------

namespace furrow::web {

std::string sweep_page(store::RunStore& st, std::int64_t id, const AsabeParams& asabe, const PageOptions& o) {
  const SweepGrid g = sweep_grid(st, id, asabe);
  const auto& spec = g.sweep["spec"];
  const std::vector<double> speeds = spec["speeds_mps"].get<std::vector<double>>();
  static const char* const colours[] = {"#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
  SvgChart ch(960, 440);
  ch.id("sweep-chart");
  ch.caption("Draft against depth, one line per speed: simulation, field runs on the grid, ASABE D497");
  ch.x_label("depth set-point / mm");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  for (std::size_t k = 0; k < speeds.size(); ++k) {
    const std::string colour = colours[k % 8], at = fmt(speeds[k], 2) + " m/s";
    std::vector<double> x, y, fx, fy, flo, fhi, ax, alo, ahi;
    for (const auto& p : g.points) {
      if (p.speed_mps != speeds[k]) continue;
      ax.push_back(p.depth_mm), alo.push_back(p.asabe_low_n), ahi.push_back(p.asabe_high_n);
      if (p.sim_mean_n) x.push_back(p.depth_mm), y.push_back(*p.sim_mean_n);
      if (p.field_mean_n) {
        fx.push_back(p.depth_mm), fy.push_back(*p.field_mean_n);
        flo.push_back(*p.field_mean_n - p.field_sd_n.value_or(0)), fhi.push_back(*p.field_mean_n + p.field_sd_n.value_or(0));
      }
    }
    ch.area("ASABE D497 +/-" + fmt(asabe.range_pct, 0) + " % at " + at, colour, ax, alo, ahi, 0.07);
    ch.line("simulated at " + at, colour, x, y, 1.8);
    ch.points("", colour, x, y, {}, {}, true, false);
    if (!fx.empty()) ch.points("field at " + at + ", bars: sd of the runs", colour, fx, fy, flo, fhi, false, true);
  }
  const std::string name = g.sweep["name"].get<std::string>();
  std::string body = "<h1>" + html_escape(name) + "</h1>\n<p>" + std::to_string(g.done) + " of " +
                     std::to_string(g.points.size()) + " grid points simulated; preset " +
                     html_escape(spec["soil_model"].get<std::string>().empty() ? spec["preset"].get<std::string>()
                                                                                : "soil model " + spec["soil_model"].get<std::string>()) +
                     (spec["tool"].get<std::string>().empty() ? "" : ", tool " + html_escape(spec["tool"].get<std::string>())) +
                     ". <a href=\"" + href("/api/sweeps/" + std::to_string(id) + "?format=csv", o) + "\">CSV</a> <a href=\"" +
                     href("/api/sweeps/" + std::to_string(id), o) + "\">JSON</a></p>\n" + ch.render() +
                     "<table><thead><tr><th>depth / mm</th><th>speed / (m/s)</th><th>job</th><th>state</th>"
                     "<th>simulated / N</th><th>field / N (runs)</th><th>ASABE D497 / N</th></tr></thead><tbody>\n";
  for (const auto& p : g.points) {
    body += "<tr><td>" + fmt(p.depth_mm, 0) + "</td><td>" + fmt(p.speed_mps, 2) + "</td><td>" +
            (p.job ? std::to_string(p.job->id) : "&ndash;") + "</td><td>" +
            (p.job ? std::string(jobs::job_state_name(p.job->state)) +
                         (p.job->state == jobs::JobState::running ? " " + fmt(100 * p.job->progress, 0) + " %" : "")
                   : "&ndash;") +
            "</td><td>" + num_or_dash(p.sim_mean_n, 0) + "</td><td>" +
            (p.field_mean_n ? mean_pm(*p.field_mean_n, p.field_sd_n) + " (" + std::to_string(p.field_runs) + ")" : "&ndash;") +
            "</td><td>" + fmt(p.asabe_n, 0) + " (" + fmt(p.asabe_low_n, 0) + " &ndash; " + fmt(p.asabe_high_n, 0) + ")</td></tr>\n";
  }
  body += "</tbody></table>\n";
  return page(name, nav(st, o), body);
}

}  // namespace furrow::web
