// The summary page: field against simulation, ASABE D497 and the tine theory, depth by depth.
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
// ---- study summary ---------------------------------------------------------------------------

// Under the summary table: where the tine theory's inputs came from.
std::string tine_note(const std::optional<TineTheory>& t, const PageOptions& o, bool links) {
  if (!t) return "";
  const std::string lab = links ? "<a href=\"" + href("/report/soil", o) + "\">virtual triaxial test</a>" : "virtual triaxial test";
  return " Tine theory: Godwin &amp; Spoor's (1977) narrow-tine draft with the DEM soil's c and &phi;, from the newest " + lab +
         " of " + html_escape(t->soil) + " (record " + std::to_string(t->record_id) + "): c = " + fmt(t->cohesion_kpa, 1) +
         " kPa, &phi; = " + fmt(t->friction_angle_deg, 1) + "&deg; (at the peaks" +
         (t->residual_cohesion_kpa && t->residual_friction_angle_deg
              ? "; once failed, from the residuals: <span class=\"tine-residual\">c = " + fmt(*t->residual_cohesion_kpa, 1) +
                    " kPa, &phi; = " + fmt(*t->residual_friction_angle_deg, 1) + "&deg;</span>, not used by the theory"
              : std::string()) +
         "), soil-tool friction &delta; = 2/3 &phi; = " +
         fmt(t->soil_tool_friction_deg, 1) + "&deg;, unit weight &gamma; = " + fmt(t->unit_weight_n_per_m3 / 1000, 2) +
         " kN/m<sup>3</sup> (particle density " + fmt(t->particle_density_kg_per_m3, 0) + " kg/m<sup>3</sup> &times; (1 &minus; the specimen's porosity " +
         fmt(t->porosity, 3) + ") &times; g), a " + fmt(1000 * t->width_m, 0) + " mm point at " + fmt(t->rake_deg, 0) +
         "&deg; rake, at each depth's field speed (1 m/s without runs).";
}

// Under the summary table: how the draft grows with depth, draft ~ d^n, for the field and for
// each simulated soil (StudySummary::field_trend, sim_trends). Nothing without a depth.
std::string trend_table(const StudySummary& sum) {
  if (sum.field_trend.points.empty() && sum.sim_trends.empty()) return "";
  std::string s = "<table class=\"trend\"><tr><th class=\"l\">depth trend: draft ~ d<sup>n</sup></th><th>n</th>"
                  "<th>standard error of n</th><th>depths / mm</th></tr>\n";
  bool any_rising = false;
  auto row = [&](const std::string& cls, const std::string& who, const DepthTrend& t) {
    std::string depths;
    bool rising = false;
    for (const auto& p : t.points) {
      depths += (depths.empty() ? "" : ", ") + depth_label(p.depth_mm);
      rising = rising || (p.levels_off && !*p.levels_off);
    }
    any_rising = any_rising || rising;
    const auto& f = t.fit;
    s += "<tr class=\"" + cls + "\"><td class=\"l\">" + who + "</td><td class=\"trend-n\">" +
         (f ? fmt(f->exponent, 2) : std::string("&ndash;")) + (rising ? " &dagger;" : "") + "</td><td>" +
         (f && f->exponent_se ? fmt(*f->exponent_se, 2) : std::string("&ndash;")) + "</td><td>" +
         (depths.empty() ? std::string("&ndash;") : depths) + "</td></tr>\n";
  };
  row("trend-field", "field (the means of its runs)", sum.field_trend);
  for (const auto& t : sum.sim_trends)
    row("trend-sim",
        std::string("simulated, ") +
            (t.calibrated && sum.model_named(t.soil) ? "soil model " + soil_label_html(*sum.model_named(t.soil))
                                                     : (t.calibrated ? "soil model " : "preset ") + html_escape(t.soil)) +
            (t.calibrated ? "" : " as printed") +
            (t.tool.empty() ? std::string() : ", tool " + html_escape(t.tool)) +
            (t.overrides.empty() ? std::string() : ", overrides <code>" + html_escape(t.overrides.dump()) + "</code>"),
        t);
  s += "</table>\n<p class=\"note\">Depth trend: n of draft = a d<sup>n</sup>, the least-squares line of ln draft on ln "
       "depth over the depths with a mean (two depths give the exact ratio, ln(D<sub>2</sub>/D<sub>1</sub>) / "
       "ln(d<sub>2</sub>/d<sub>1</sub>); the standard error needs three). n = 1: the draft grows in proportion to the depth; n = 2: "
       "as its square. Each simulated soil is its newest done pass at each depth, also where the table above shows a newer "
       "soil's." +
       std::string(any_rising ? " &dagger; a depth whose simulated curve does not level off is in the fit." : "") + "</p>\n";
  return s;
}

std::string summary_table(const StudySummary& sum, const PageOptions& o, bool links) {
  auto no_spread = [](const std::string& of) { return "<span class=\"na\" title=\"a spread needs two " + of + "\">n/a</span>"; };
  const auto& ap = sum.asabe;
  const auto& tine = sum.tine;
  std::string s = "<table class=\"summary\"><tr><th>depth / mm</th><th>field runs</th><th>field mean &plusmn; std. dev. / N</th>"
                  "<th>field range of run means / N</th><th>simulated mean &plusmn; spread / N (replicas)</th>"
                  "<th title=\"(simulated &minus; field) / field\">relative error, signed</th><th class=\"l\">simulation's soil</th><th>field fluctuation, peak-to-peak / N</th>"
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
    // A spread needs two runs: one run's has none ("n/a", not "± 0").
    s += "<td>" + (!f ? std::string("&ndash;") : f->runs > 1 ? mean_pm(f->mean, f->sd) : fmt(f->mean, 0) + " &plusmn; " + no_spread("runs")) + "</td>";
    s += "<td>" + (!f ? std::string("&ndash;") : f->runs > 1 ? fmt(f->min, 0) + " &ndash; " + fmt(f->max, 0) : no_spread("runs")) + "</td>";
    // levels_off is null until the job is done, so only a done curve that rises is marked.
    const bool rising = sim.job && sim.rising();
    any_rising = any_rising || rising;
    const int reps = sim.replica_count();
    any_replicas = any_replicas || (sim.job && reps > 1);
    std::string simtxt;
    if (!sim.job) simtxt = "no job";
    else if (sim.mean) {
      simtxt = sim.spread_n ? mean_pm(*sim.mean, sim.spread_n) : fmt(*sim.mean, 0) + " &plusmn; " + no_spread("replicas");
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
    s += "<td class=\"error\">" + (e.signed_error_pct ? signed_pct(*e.signed_error_pct) : std::string("&ndash;")) +
         (rising ? " &dagger;" : "") + "</td>";
    const store::SoilModel* m = sum.model_named(sim.soil_model);
    any_soil = any_soil || !sim.soil_model.empty();
    std::string role = role_html(e.role, sim.soil_model);
    // The report document holds the study's model only.
    if (m && (links || m == sum.soil_model()))
      role = "<a href=\"" + soil_href(*m, o, !links, m == sum.soil_model()) + "\">" + role + "</a>";
    if (m) role += "<br>" + soil_label_html(*m);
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
       "Relative error, signed = (simulated &minus; field) / field: positive where the simulation is above the field, "
       "negative where it is below. n/a: a spread needs two runs (or two replicas). " +
       std::string(any_soil ? "Soil: at the <i>training</i> depth the calibrated soil's one unknown was chosen so that the "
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
  s += trend_table(sum);
  return s;
}

namespace {
// The summary chart's y scale: from zero to the field's and the simulation's values (with their
// bars) and ASABE D497's nominal line at the rows' depths, so that the comparison fills the plot;
// the ASABE band and the tine theory above it are clipped at the top and stated in text.
double comparison_top(const StudySummary& sum) {
  double top = 0;
  for (const auto& e : sum.depths) {
    if (e.field) top = std::max(top, e.field->max);
    if (e.sim.job && e.sim.mean) top = std::max(top, *e.sim.mean + e.sim.spread_n.value_or(0));
    top = std::max(top, e.asabe_n);
  }
  if (!(top > 0)) return 1000;
  const auto ticks = nice_ticks(0, 1.12 * top, 6);
  const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : top;
  return std::ceil(1.12 * top / step - 1e-9) * step;
}

// The tine theory's line over the chart's depths `ax`, clipped at `top`; where it is off the
// scale, its value at each row's depth is written under the top edge ("↑ 14.9 kN").
void draw_tine(SvgChart& ch, const TineTheory& tine, const std::vector<double>& ax, double top) {
  double v = 0;  // over the chart's depths at the rows' mean speed; the table gives each row's own
  for (const auto& d : tine.depths) v += d.speed_mps;
  v /= double(tine.depths.size());
  std::vector<double> tx, ty;
  try {
    for (const double d : ax) ty.push_back(tine.draft_n(d, v)), tx.push_back(d);
  } catch (const std::invalid_argument&) {
    tx.clear(), ty.clear();
  }
  std::string above;
  for (const auto& d : tine.depths)
    if (d.draft_n > top) above += (above.empty() ? "" : ", ") + fmt(d.draft_n / 1000, 1) + " kN at " + depth_label(d.depth_mm) + " mm";
  ch.line("tine theory (Godwin & Spoor) with the DEM soil's c and phi (c " + fmt(tine.cohesion_kpa, 1) + " kPa, phi " +
              fmt(tine.friction_angle_deg, 1) + " deg)" + (above.empty() ? "" : ", above the scale: " + above),
          kTineColour, tx, ty, 1.8);
  ch.line_attrs("data-series=\"tine\"");
  for (const auto& d : tine.depths)
    if (d.draft_n > top)
      ch.text(d.depth_mm, top, "\u2191 " + fmt(d.draft_n / 1000, 1) + " kN", kTineColour,
              "class=\"tine-off-scale\" data-depth=\"" + depth_label(d.depth_mm) + "\"", 0, 14, "middle");
}
}  // namespace

std::string summary_chart(const StudySummary& sum, const std::string& id) {
  const analysis::AsabeD497& asabe = sum.asabe;
  SvgChart ch(960, 440);
  ch.id(id);
  ch.caption(sum.tine ? "Draft against depth: field, simulation, ASABE D497 and tine theory"
                      : "Draft against depth: field, simulation and ASABE D497");
  ch.x_label("depth set-point / mm (field and simulation drawn side by side about each depth)");
  ch.y_label("draft / N");
  const double top = comparison_top(sum);
  ch.y_range(0, top);
  std::vector<double> depths;
  double speed_sum = 0;
  for (const auto& e : sum.depths) depths.push_back(e.depth_setpoint_mm), speed_sum += e.speed_mps;
  const double lo = depths.empty() ? 150 : std::max(1.0, depths.front() - 30);
  const double hi = depths.empty() ? 300 : depths.back() + 30;
  const double speed = depths.empty() ? 1.0 : speed_sum / double(depths.size());
  // The field left of its depth and the simulation right of it, 2.5 % of the axis apart each
  // way, so that a simulation on the field's value does not hide it.
  const double dodge = 0.025 * (hi - lo);
  ch.x_range(lo, hi);
  // One series per kind of simulated value: Table 1 as printed, the calibrated soil at its
  // training depth and at held-out depths (filled and hollow), and curves that do not level off.
  struct Series {
    std::vector<double> x, y, lo, hi;
    std::vector<std::string> attrs;
    bool bars = false;  // some point has a replicas' spread
    void add(double d, double m, const std::optional<double>& sd, std::string a) {
      x.push_back(d), y.push_back(m), attrs.push_back(std::move(a));
      lo.push_back(sd ? m - *sd : m), hi.push_back(sd ? m + *sd : m);
      bars = bars || sd.has_value();
    }
  } printed, training, held_out, rising, field;
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    const std::string at = "data-depth=\"" + depth_label(d) + "\"";
    if (e.field) {
      field.add(d - dodge, e.field->mean, std::nullopt, "data-series=\"field\" " + at);
      field.lo.back() = e.field->min, field.hi.back() = e.field->max;
    }
    if (e.sim.job && e.sim.mean) {
      // A curve that does not level off has no steady value: its window mean is drawn apart.
      Series& to = e.sim.rising()                 ? rising
                   : e.role == SimRole::training ? training
                   : e.role == SimRole::held_out ? held_out
                                                 : printed;
      to.add(d + dodge, *e.sim.mean, e.sim.spread_n, "data-series=\"simulation\" " + at);
      if (e.signed_error_pct)
        ch.text(d + dodge, *e.sim.mean, signed_pct(*e.signed_error_pct), "#222",
                "class=\"error-label\" " + at + " data-error-pct=\"" + fmt(*e.signed_error_pct, 3) + "\"", 9, 4);
    }
  }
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
  if (sum.tine && !sum.tine->depths.empty()) draw_tine(ch, *sum.tine, ax, top);
  auto draw = [&](const Series& se, const std::string& legend, const char* colour, bool hollow) {
    const std::string bars = se.bars ? ", bars: sd of the replicas" : "";
    ch.points(legend + bars, colour, se.x, se.y, se.bars ? se.lo : std::vector<double>{},
              se.bars ? se.hi : std::vector<double>{}, true, hollow);
    ch.point_attrs(se.attrs);
  };
  const bool soil = !training.x.empty() || !held_out.x.empty();
  if (!printed.x.empty() || (rising.x.empty() && !soil))
    draw(printed, soil ? "simulated mean, Table 1 as printed" : "simulated mean", kSimColour, false);
  if (!training.x.empty()) draw(training, "simulated, calibrated soil at its training depth", kSoilColour, false);
  if (!held_out.x.empty()) draw(held_out, "simulated, calibrated soil: held-out prediction", kSoilColour, true);
  if (!rising.x.empty()) draw(rising, "simulated, does not level off: the mean of its MSER-5 window", kRisingSimColour, false);
  // The field last, on top: a simulated square close to it must not hide it.
  ch.points("field mean, bars: range of the run means", "#1f77b4", field.x, field.y, field.lo, field.hi, false);
  ch.point_attrs(field.attrs);
  return ch.render();
}

std::string asabe_form(const analysis::AsabeD497& a, const PageOptions& o) {
  std::string s = "<form class=\"asabe noprint\" method=\"get\" action=\"" + href("/report/summary", o) +
                  "\">ASABE D497 band: texture <select name=\"texture\">";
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

}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string summary_page(store::RunStore& st, const analysis::AsabeD497& asabe, const PageOptions& o) {
  const auto sum = comparison::study_summary(st, asabe);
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

}  // namespace furrow::web
