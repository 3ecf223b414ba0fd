// The soil model's page: its parameters beside Table 1's bond, its trials, and the soil laboratory's records.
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
// ---- soil model ------------------------------------------------------------------------------

std::string sci_or_dash(const std::optional<double>& v) { return v ? sci_html(*v) : std::string("&ndash;"); }

bool cohesive_model(const store::SoilModel& m) {
  return m.calibration.is_object() && m.calibration.value("soil_law", "cemented") == "cohesive";
}

std::string soil_unknown(const store::SoilModel& m) { return cohesive_model(m) ? "contact cohesion" : "bond strength"; }

std::string soil_chart(const SoilView& v, const std::string& id) {
  const auto& m = v.model;
  SvgChart ch(440, 400);
  ch.id(id);
  ch.caption("Simulated steady draft at " + depth_label(m.depth_setpoint_mm) + " mm against the " + soil_unknown(m) + " tried");
  ch.x_label(cohesive_model(m) ? "contact cohesion k_coh / Pa (log scale)" : "bond strength, normal = shear / Pa (log scale)");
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
  std::sort(sorted.begin(), sorted.end(), [](const simlink::StrengthTrial& a, const simlink::StrengthTrial& b) { return a.strength_pa < b.strength_pa; });
  std::vector<double> lx, ly;
  for (const auto& t : sorted) lx.push_back(t.strength_pa), ly.push_back(t.mean_n);
  ch.line("", kSoilColour, lx, ly, 1.0);
  std::vector<double> px, py, plo, phi, rx, ry, cx, cy, clo, chi;
  for (const auto& t : v.trials) {
    const double e = t.sem_n;
    const bool chosen = t.strength_pa == m.strength_pa;
    const bool level = t.replica_levels_off.empty() || t.levels_off();  // unknown: drawn as level
    auto& x = chosen ? cx : level ? px : rx;
    auto& y = chosen ? cy : level ? py : ry;
    x.push_back(t.strength_pa), y.push_back(t.mean_n);
    if (chosen) clo.push_back(t.mean_n - e), chi.push_back(t.mean_n + e);
    else if (&x == &px) plo.push_back(t.mean_n - e), phi.push_back(t.mean_n + e);
  }
  if (!px.empty()) ch.points("trial, bars: standard error of its mean", kSoilColour, px, py, plo, phi);
  if (!rx.empty()) ch.points("trial that does not level off", kRisingSimColour, rx, ry);
  if (!cx.empty()) ch.points("the strength chosen", kSimColour, cx, cy, clo, chi, true);
  return ch.render();
}

// The cohesive soil's contact: its cohesion (the unknown) and what was fixed.
std::string cohesive_parameters(const store::SoilModel& m) {
  const auto& bed = m.preset.is_object() && m.preset.contains("bed") ? m.preset["bed"] : nlohmann::json::object();
  const auto contact = [&](const char* k) { return number_at(bed, {"soil_contact", k}); };
  std::string s = "<table class=\"soil-params\"><tr><th class=\"l\">the soil's contact</th><th>this model</th>"
                  "<th>preset " + html_escape(m.base_preset) + "</th></tr>\n";
  s += "<tr><td class=\"l\">contact cohesion k<sub>coh</sub> / Pa</td><td><b>" + sci_or_dash(contact("cohesion_pa")) +
       "</b></td><td>&ndash;</td></tr>\n";
  s += "<tr><td class=\"l\">bridge foot &lambda; (of the smaller radius)</td><td>" +
       num_or_dash(contact("cohesion_radius_multiplier"), 2) + "</td><td>&ndash;</td></tr>\n";
  s += "<tr><td class=\"l\">rolling friction &mu;<sub>r</sub></td><td>" +
       num_or_dash(contact("rolling_friction").value_or(0.0), 2) + "</td><td>0</td></tr>\n";
  s += "<tr><td class=\"l\">bonds</td><td>none</td><td>Table 1's</td></tr>\n";
  s += "<tr><td class=\"l\">normal / shear stiffness / (N/m)</td><td>" + sci_or_dash(contact("normal_stiffness_n_per_m")) +
       " / " + sci_or_dash(contact("shear_stiffness_n_per_m")) + "</td><td>the same</td></tr>\n";
  s += "<tr><td class=\"l\">friction</td><td>" + num_or_dash(contact("friction"), 2) + "</td><td>the same</td></tr>\n";
  s += "<tr><td class=\"l\">rest before the tool / s</td><td>" +
       num_or_dash(number_at(m.preset, {"rest_before_bonding_s"}), 3) + "</td><td>&ndash;</td></tr>\n</table>\n";
  s += "<p class=\"note\">The calibration fits the contact cohesion only; every contact, a new one too, pulls with "
       "k<sub>coh</sub> times its bridge's area (docs/dem-model.md). The rest is the base preset's.</p>\n";
  return s;
}

// The bond this model has beside Table 1's, and the contact it keeps from its base preset.
std::string soil_parameters(const store::SoilModel& m) {
  if (cohesive_model(m)) return cohesive_parameters(m);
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
  SvgChart ch(470, 360);
  ch.id(id);
  ch.caption("Triaxial test of " + v.record.soil + ": Mohr circles at the peaks" +
             (v.fit ? v.residual_fit ? " and the Mohr-Coulomb envelopes of the peaks and the residuals" : " and the Mohr-Coulomb envelope"
                    : ""));
  ch.x_label("normal stress / kPa");
  ch.y_label("shear stress / kPa");
  ch.y_from_zero(true);
  std::vector<MohrCircle> circles;
  for (std::size_t k = 0; k < v.tests.size(); ++k)
    circles.push_back({v.tests[k].confining_kpa, v.tests[k].peak_deviator_kpa,
                       "sigma3 " + fmt(v.tests[k].confining_kpa, 0) + " kPa", kRunColours[k % std::size(kRunColours)]});
  std::vector<MohrEnvelope> envelopes;
  if (v.fit) envelopes.push_back({v.fit->cohesion_kpa, v.fit->friction_angle_deg, kAverageColour, "envelope"});
  if (v.residual_fit)
    envelopes.push_back({v.residual_fit->cohesion_kpa, v.residual_fit->friction_angle_deg, kResidualColour, "residual envelope"});
  draw_mohr(ch, circles, envelopes);
  return ch.render();
}

// c and phi of a record, for the comparison table: "107.4 &plusmn; 1.2" and "23.6".
std::string lab_c(const TriaxialView* v) {
  if (!v) return "no test";
  if (!v->fit) return "&ndash; (one pressure)";
  return fmt(v->fit->cohesion_kpa, 1) + (v->fit->cohesion_se_kpa ? " &plusmn; " + fmt(*v->fit->cohesion_se_kpa, 1) : std::string());
}
std::string lab_phi(const TriaxialView* v) { return v && v->fit ? fmt(v->fit->friction_angle_deg, 1) : "&ndash;"; }
// The same of the residual envelope; a dash for a record without one.
std::string lab_residual_c(const TriaxialView* v) {
  if (!v || !v->residual_fit) return "&ndash;";
  const auto& f = *v->residual_fit;
  return fmt(f.cohesion_kpa, 1) + (f.cohesion_se_kpa ? " &plusmn; " + fmt(*f.cohesion_se_kpa, 1) : std::string());
}
std::string lab_residual_phi(const TriaxialView* v) {
  return v && v->residual_fit ? fmt(v->residual_fit->friction_angle_deg, 1) : "&ndash;";
}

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
    if (v->residual_fit) {
      const auto& r = *v->residual_fit;
      s += "From the residuals (each test's mean over the last tenth of the strain, the post-peak plateau): c = <b "
           "class=\"lab-c-residual\">" + fmt(r.cohesion_kpa, 1) + " kPa</b>" +
           (r.cohesion_se_kpa ? " (standard error " + fmt(*r.cohesion_se_kpa, 1) + " kPa)" : std::string()) +
           ", &phi; = <b class=\"lab-phi-residual\">" + fmt(r.friction_angle_deg, 1) + "&deg;</b>; fit residual " +
           num_or_dash(r.residual_kpa, 2) + " kPa" +
           (f.cohesion_kpa > 0 ? "; residual c / peak c = <b class=\"lab-c-kept\">" + fmt(100 * r.cohesion_kpa / f.cohesion_kpa, 0) +
                                     " %</b>. "
                               : ". ");
    } else {
      s += "The record has no residual envelope (a record older than the fit). ";
    }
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
         num_or_dash(t.residual_deviator_kpa, 1) + (t.residual_after_peak == false ? " &Dagger;" : "") + "</td><td>" +
         pct(t.final_volumetric_strain, 2) + "</td><td>" +
         num_or_dash(t.bonds_broken, 0) + "</td><td>" + pct(t.servo_max_error, 2) + "</td></tr>\n";
  s += "</table>\n";
  if (std::any_of(v->tests.begin(), v->tests.end(), [](const TriaxialView::Test& t) { return t.residual_after_peak == false; }))
    s += "<p class=\"note lab-late\">&Dagger; The peak is in the last tenth of the strain: the curve still rises at the end of "
         "loading, so its residual is not a post-peak plateau, and the residual envelope does not describe the failed soil.</p>\n";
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
       "fitted to the peaks, and again to the residuals (the post-peak plateau: what is left of the soil's strength once it "
       "has failed, so whether it keeps its cohesion when remoulded). The newest test of the calibrated model and of its "
       "base preset as printed:</p>\n";
  s += "<table class=\"lab-compare\"><tr><th class=\"l\">soil</th><th>c / kPa</th><th>&phi; / deg</th>"
       "<th>residual c / kPa</th><th>residual &phi; / deg</th><th class=\"l\">from</th></tr>\n";
  auto row = [&](const std::string& name, const TriaxialView* r, const std::string& from) {
    s += "<tr><td class=\"l\">" + name + "</td><td>" + lab_c(r) + "</td><td>" + lab_phi(r) + "</td><td class=\"residual\">" +
         lab_residual_c(r) + "</td><td class=\"residual\">" + lab_residual_phi(r) + "</td><td class=\"l\">" +
         (r ? from + ", record " + std::to_string(r->record.id) : std::string("&ndash;")) + "</td></tr>\n";
  };
  row("calibrated model " + html_escape(m.name), lm, "DEM, virtual triaxial");
  row("preset " + html_escape(m.base_preset) + " as printed", lb, "DEM, virtual triaxial");
  s += "<tr class=\"lab-range\"><td class=\"l\">the study's soil: a loam or clay loam at 19 % moisture</td><td>about 10 &ndash; 40</td>"
       "<td>about 25 &ndash; 35</td><td>&ndash;</td><td>&ndash;</td><td class=\"l\">the documented range for such soils</td></tr>\n";
  s += "<tr class=\"lab-range\"><td class=\"l\">a measured clay at bulk density 1.55 g/cm<sup>3</sup></td><td>30</td><td>36</td>"
       "<td>&ndash;</td><td>&ndash;</td><td class=\"l\">Horn &amp; Fleige 2003</td></tr>\n</table>\n";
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
  s += "<p>The " + std::string(cohesive_model(m) ? "cohesive" : "cemented") + " soil calibrated on preset <b>" +
       html_escape(m.base_preset) + "</b> against the field at " + depth_link(m.depth_setpoint_mm) + ": " +
       (cohesive_model(m) ? "contact cohesion" : "bond strength (normal = shear)") + " <b class=\"strength\">" +
       sci_html(m.strength_pa) +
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

  s += "<" + h + ">Trials</" + h + ">\n<table class=\"trials\"><tr><th>trial</th><th>" + soil_unknown(m) + " / Pa</th>"
       "<th>simulated mean &plusmn; s.e.m. / N</th><th>std. dev. of the replicas / N (replicas)</th>"
       "<th>off the target / %</th><th>levels off?</th><th>wall time / s</th></tr>\n";
  for (std::size_t k = 0; k < v.trials.size(); ++k) {
    const auto& t = v.trials[k];
    const bool chosen = t.strength_pa == m.strength_pa;
    const int replicas = std::max<int>(1, int(t.replica_means_n.size()));
    s += std::string("<tr class=\"trial") + (chosen ? " chosen" : "") + "\"><td>" + std::to_string(k + 1) +
         (chosen ? " (chosen)" : "") + "</td><td>" + sci_html(t.strength_pa) + "</td><td>" + mean_pm(t.mean_n, t.sem_n) +
         "</td><td>" + (replicas > 1 ? fmt(t.spread_n, 0) : std::string("&ndash;")) + " (" +
         std::to_string(replicas) + ")</td><td>" +
         (m.target_n != 0 ? fmt(100.0 * (t.mean_n - m.target_n) / m.target_n, 1) : std::string("&ndash;")) + "</td><td>" +
         (t.replica_levels_off.empty() ? "&ndash;" : t.levels_off() ? "yes" : "<b>no</b>") + "</td><td>" +
         (t.wall_time_s > 0 ? fmt(t.wall_time_s, 0) : std::string("&ndash;")) +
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
            "</td><td>" + (e.signed_error_pct ? signed_pct(*e.signed_error_pct) : std::string("&ndash;")) + "</td></tr>\n";
  }
  s += "<" + h + ">Simulated with it</" + h + ">\n";
  if (used.empty()) {
    s += "<p>No depth shown in the study summary has been simulated with this model yet.</p>\n";
  } else {
    s += "<table class=\"used\"><tr><th>depth</th><th class=\"l\">role</th><th>field mean &plusmn; std. dev. / N</th>"
         "<th>simulated mean &plusmn; spread / N (replicas)</th><th>relative error, (simulated &minus; field) / field</th></tr>\n" +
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
         "<a href=\"" + (in_document ? std::string("#soil") : href("/report/soil", o)) + "\">" + soil_label_html(*m) +
         "</a> (its " + soil_unknown(*m) + " fitted to the field mean at " + depth_label(m->depth_setpoint_mm) + " mm, " +
         fmt(m->target_n, 0) + " N" + (m->converged ? "" : "; the search did not converge") +
         ").<br><span class=\"note detail\">model " + html_escape(m->name) + "</span></p>\n";
}

}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string soil_page(store::RunStore& st, const std::optional<std::string>& name, const PageOptions& o) {
  const auto v = load_soil(st, name);
  return page("Soil model " + v.model.name, nav(st, o), soil_body(v, o, false));
}

}  // namespace furrow::web
