// The soil laboratory's runs (soil_lab.hpp): spec from JSON, the test, its outputs and record.
#include "furrow/campaign/soil_lab.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/simlink/soil_test.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_tests.hpp"
#include "furrow/web/svg_chart.hpp"

namespace furrow::campaign {

namespace {

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

// Three charts in one file: deviator stress and volumetric strain against axial strain, and the
// Mohr circles at the peaks with the fitted envelope.
std::string triaxial_svg(const simlink::TriaxialResult& r) {
  web::SvgChart q(820, 340), v(820, 260), m(820, 440);
  q.x_label("axial strain (%)");
  q.y_label("deviator stress q (kPa)");
  q.y_from_zero(true);
  q.caption("triaxial, preset " + r.preset + ", " + std::to_string(r.sample.spheres) + " spheres, porosity " +
            web::fmt(r.sample.porosity, 3));
  v.x_label("axial strain (%)");
  v.y_label("volumetric strain (%, compression +)");
  m.x_label("normal stress (kPa)");
  m.y_label("shear stress (kPa)");
  m.y_from_zero(true);
  std::vector<web::MohrCircle> circles;
  for (std::size_t k = 0; k < r.tests.size(); ++k) {
    const auto& c = r.tests[k];
    const std::string col = kColours[k % 6];
    std::vector<double> ea, ev;
    for (const double e : c.axial_strain) ea.push_back(100 * e);
    for (const double e : c.volumetric_strain) ev.push_back(100 * e);
    const std::string label = web::fmt(c.confining_kpa, 0) + " kPa: peak q " + web::fmt(c.peak_deviator_kpa, 1) + " kPa";
    q.line(label, col, ea, c.deviator_kpa, 1.4);
    v.line(web::fmt(c.confining_kpa, 0) + " kPa", col, ea, ev, 1.4);
    circles.push_back({c.confining_kpa, c.peak_deviator_kpa, web::fmt(c.confining_kpa, 0) + " kPa", col});
  }
  std::vector<web::MohrEnvelope> envelopes;
  if (r.mohr_coulomb)
    envelopes.push_back({r.mohr_coulomb->cohesion_kpa, r.mohr_coulomb->friction_angle_deg, "#222222", "envelope of the peaks"});
  if (r.mohr_coulomb_residual)
    envelopes.push_back({r.mohr_coulomb_residual->cohesion_kpa, r.mohr_coulomb_residual->friction_angle_deg, "#999999",
                         "residual envelope"});
  const double s1_max = draw_mohr(m, circles, envelopes);
  // Circles drawn round: the shear axis spans what the normal axis does per pixel (the plot
  // area is about 720 x 350 px of the 820 x 440 chart).
  m.y_range(0, s1_max * 1.05 * 350.0 / 720.0);
  auto at = [](std::string svg, int y) { return svg.replace(svg.find("<svg"), 4, "<svg y=\"" + std::to_string(y) + "\""); };
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"820\" height=\"1060\">\n" + at(q.render(), 0) + "\n" +
         at(v.render(), 350) + "\n" + at(m.render(), 620) + "\n</svg>\n";
}

// Two charts: shear stress and dilation against displacement, and the peaks with the envelope.
std::string shear_svg(const simlink::ShearResult& r) {
  web::SvgChart t(820, 340), d(820, 260), e(820, 300);
  t.x_label("shear displacement (mm)");
  t.y_label("shear stress (kPa)");
  t.y_from_zero(true);
  t.caption("direct shear, preset " + r.preset + ", " + std::to_string(r.sample.spheres) + " spheres, porosity " +
            web::fmt(r.sample.porosity, 3));
  d.x_label("shear displacement (mm)");
  d.y_label("top platen rise (mm)");
  e.x_label("normal stress (kPa)");
  e.y_label("shear stress at failure (kPa)");
  e.y_from_zero(true);
  std::vector<double> sn, tp, tr;
  for (std::size_t k = 0; k < r.tests.size(); ++k) {
    const auto& c = r.tests[k];
    const std::string col = kColours[k % 6];
    std::vector<double> dx, dz;
    for (const double v : c.displacement_m) dx.push_back(1000 * v);
    for (const double v : c.dilation_m) dz.push_back(1000 * v);
    t.line(web::fmt(c.normal_kpa, 0) + " kPa: peak " + web::fmt(c.peak_shear_kpa, 1) + " kPa", col, dx, c.shear_kpa, 1.4);
    d.line(web::fmt(c.normal_kpa, 0) + " kPa", col, dx, dz, 1.4);
    sn.push_back(c.normal_kpa), tp.push_back(c.peak_shear_kpa), tr.push_back(c.residual_shear_kpa);
  }
  e.points("peaks", "#1f77b4", sn, tp);
  e.points("residuals (last tenth of the displacement)", "#999999", sn, tr, {}, {}, false, true);
  const double hi = sn.empty() ? 0 : *std::max_element(sn.begin(), sn.end()) * 1.1;
  auto envelope = [&](const std::optional<simlink::MohrCoulombFit>& f, const std::string& what, const char* colour) {
    if (!f || sn.empty()) return;
    e.line(what + ": c " + web::fmt(f->cohesion_kpa, 1) + " kPa, phi " + web::fmt(f->friction_angle_deg, 1) + " deg", colour,
           {0, hi}, {f->cohesion_kpa, f->cohesion_kpa + std::tan(f->friction_angle_deg * 3.14159265358979323846 / 180) * hi}, 1.6,
           true);
    e.x_range(0, hi);
  };
  envelope(r.mohr_coulomb, "peaks", "#222222");
  envelope(r.mohr_coulomb_residual, "residual", "#999999");
  auto at = [](std::string svg, int y) { return svg.replace(svg.find("<svg"), 4, "<svg y=\"" + std::to_string(y) + "\""); };
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"820\" height=\"920\">\n" + at(t.render(), 0) + "\n" +
         at(d.render(), 350) + "\n" + at(e.render(), 620) + "\n</svg>\n";
}

std::vector<double> numbers(const JsonObject& o, std::string_view key) {
  std::vector<double> out;
  const auto& a = o.array(key);
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number()) o.fail(key, "element " + std::to_string(i) + " is not a number");
    out.push_back(a[i].get<double>());
  }
  return out;
}

simlink::SoilSampleSpec sample_from(const JsonObject& o) {
  simlink::SoilSampleSpec s;
  s.spheres = o.integer_in("spheres", s.spheres, 50, 2000000);
  s.seed = std::uint64_t(o.integer_in("seed", 1, 0, 1LL << 53));
  s.bonds = o.string_or("bonds", s.bonds);
  if (o.has("bond_strength_pa") && !o.get("bond_strength_pa").is_null()) s.bond_strength_pa = o.number("bond_strength_pa");
  if (o.has("friction") && !o.get("friction").is_null()) s.friction = o.number("friction");
  s.bonding_pressure_kpa = o.number_or("bonding_kpa", s.bonding_pressure_kpa);
  s.compaction_friction = o.number_or("compaction_friction", s.compaction_friction);
  return s;
}

struct Specs {
  simlink::TriaxialSpec triaxial;
  simlink::ShearBoxSpec shear;
};

Specs specs_of(const SoilLabRun& run, const simlink::SimPreset& preset) {
  if (run.test != "triaxial" && run.test != "shear")
    throw Error("soiltest: test must be \"triaxial\" or \"shear\" (got \"" + run.test + "\")");
  if (!run.spec.is_object()) throw Error("soiltest spec: must be a JSON object");
  const JsonObject o(run.spec, "soiltest spec");
  Specs s;
  if (run.test == "triaxial") {
    o.only({"pressures_kpa", "spheres", "seed", "bonds", "bond_strength_pa", "friction", "bonding_kpa", "compaction_friction",
            "inertial_number", "curve_points", "final_strain", "strain_rate"});
    auto& t = s.triaxial;
    t.sample = sample_from(o);
    if (o.has("pressures_kpa")) t.confining_kpa = numbers(o, "pressures_kpa");
    t.final_axial_strain = o.number_or("final_strain", t.final_axial_strain);
    t.strain_rate_per_s = o.number_or("strain_rate", t.strain_rate_per_s);
    t.inertial_number = o.number_or("inertial_number", t.inertial_number);
    t.curve_points = int(o.integer_in("curve_points", t.curve_points, 10, 100000));
    simlink::validate(preset, t);
  } else {
    o.only({"pressures_kpa", "spheres", "seed", "bonds", "bond_strength_pa", "friction", "bonding_kpa", "compaction_friction",
            "inertial_number", "curve_points", "displacement", "height_over_side", "speed_mps"});
    auto& t = s.shear;
    t.sample = sample_from(o);
    if (o.has("pressures_kpa")) t.normal_kpa = numbers(o, "pressures_kpa");
    t.final_displacement_ratio = o.number_or("displacement", t.final_displacement_ratio);
    t.height_over_side = o.number_or("height_over_side", t.height_over_side);
    t.speed_mps = o.number_or("speed_mps", t.speed_mps);
    t.inertial_number = o.number_or("inertial_number", t.inertial_number);
    t.curve_points = int(o.integer_in("curve_points", t.curve_points, 10, 100000));
    simlink::validate(preset, t);
  }
  return s;
}

void write_text(const std::filesystem::path& f, const std::string& text) {
  if (f.empty()) return;
  if (f.has_parent_path()) std::filesystem::create_directories(f.parent_path());
  std::ofstream o(f);
  o << text;
  if (!o) throw Error(f.string() + ": cannot write");
}

}  // namespace

void check_soil_lab(const SoilLabRun& run) { specs_of(run, simlink::SimPreset::load(run.preset)); }

SoilLabOutcome run_soil_lab(const SoilLabRun& run) {
  const simlink::SimPreset preset = simlink::SimPreset::load(run.preset);
  const Specs specs = specs_of(run, preset);  // every field checked before any work
  SoilLabOutcome out;
  nlohmann::json curves = nlohmann::json::array();
  if (run.test == "triaxial") {
    const auto r = simlink::run_triaxial(preset, specs.triaxial, run.progress, run.threads);
    if (!run.out_h5.empty()) r.write_h5(run.out_h5);
    write_text(run.svg, triaxial_svg(r));
    out.summary = r.to_json();
    for (const auto& c : r.tests)
      curves.push_back({{"confining_kpa", c.confining_kpa}, {"axial_strain", c.axial_strain},
                        {"volumetric_strain", c.volumetric_strain}, {"deviator_kpa", c.deviator_kpa}});
  } else {
    const auto r = simlink::run_shear_box(preset, specs.shear, run.progress, run.threads);
    if (!run.out_h5.empty()) r.write_h5(run.out_h5);
    write_text(run.svg, shear_svg(r));
    out.summary = r.to_json();
    for (const auto& c : r.tests)
      curves.push_back({{"normal_kpa", c.normal_kpa}, {"displacement_m", c.displacement_m}, {"shear_kpa", c.shear_kpa},
                        {"dilation_m", c.dilation_m}});
  }
  out.curves = {{"tests", curves}};
  if (!run.db.empty()) {
    if (!std::filesystem::exists(run.db)) throw Error("--db: " + run.db.string() + ": no such file");
    store::RunStore st(run.db.string());
    store::SoilTestRecord rec;
    rec.soil = run.soil.empty() ? preset.name : run.soil;
    rec.kind = run.test;
    rec.summary = out.summary;
    rec.curves = out.curves;
    rec.h5_path = run.out_h5.empty() ? std::string() : std::filesystem::absolute(run.out_h5).string();
    out.record_id = store::SoilTests(st.db()).add(rec);
  }
  return out;
}

namespace {
// printf into a string.
template <class... A>
void put(std::string& out, const char* f, A... a) {
  char b[512];
  std::snprintf(b, sizeof b, f, a...);
  out += b;
}
}  // namespace

std::string soil_lab_text(const nlohmann::json& r) {
  std::string o;
  const auto& s = r.at("sample");
  const bool tri = r.at("kind") == "triaxial";
  put(o, "%s, preset %s: %lld spheres, %lld bonds, porosity %.3f (interior; %.3f whole cell), specimen %.3f x %.3f x %.3f m "
         "(%.0f s to make)\n",
      tri ? "triaxial" : "direct shear", r.at("preset").get<std::string>().c_str(), s.at("spheres").get<long long>(),
      s.at("bonds").get<long long>(), s.at("porosity").get<double>(), s.at("bulk_porosity").get<double>(),
      s.at("side_m")[0].get<double>(), s.at("side_m")[1].get<double>(), s.at("side_m")[2].get<double>(),
      s.at("build_wall_time_s").get<double>());
  for (const auto& c : r.at("tests")) {
    if (tri)
      put(o, "  %6.1f kPa: peak q %7.1f kPa at %4.1f %% strain, residual %7.1f kPa, vol. strain %+5.2f %%, ",
          c.at("confining_kpa").get<double>(), c.at("peak_deviator_kpa").get<double>(), 100 * c.at("axial_strain_at_peak").get<double>(),
          c.at("residual_deviator_kpa").get<double>(), 100 * c.at("final_volumetric_strain").get<double>());
    else
      put(o, "  %6.1f kPa: peak tau %7.1f kPa at %4.1f mm, residual %7.1f kPa, dilation %+5.2f mm, ", c.at("normal_kpa").get<double>(),
          c.at("peak_shear_kpa").get<double>(), 1000 * c.at("displacement_at_peak_m").get<double>(),
          c.at("residual_shear_kpa").get<double>(), 1000 * c.at("final_dilation_m").get<double>());
    put(o, "%lld bonds broken, servo error max %.2f %% mean %.2f %%, I %.1e, %.0f s\n", c.at("bonds_broken").get<long long>(),
        100 * c.at("servo_max_error").get<double>(), 100 * c.at("servo_mean_error").get<double>(), c.at("inertial_number").get<double>(),
        c.at("wall_time_s").get<double>());
  }
  const auto& peak = r.at("mohr_coulomb");
  if (peak.is_null()) {
    put(o, "one %s: no Mohr-Coulomb fit (one point cannot separate c from phi)\n", tri ? "confining pressure" : "normal stress");
  } else {
    // Peak and residual side by side: whether the soil keeps its cohesion once it has failed.
    const nlohmann::json none;
    const auto& res = r.contains("mohr_coulomb_residual") ? r["mohr_coulomb_residual"] : none;
    o += "Mohr-Coulomb           c / kPa   phi / deg     rms misfit / kPa   points\n";
    for (const auto* f : {&peak, &res}) {
      const char* what = f == &peak ? "from the peaks   " : "from the residual";
      if (f->is_null()) {
        put(o, "  %s   (not in this summary)\n", what);
        continue;
      }
      put(o, "  %s %9.2f %11.2f %20.2f %8lld\n", what, f->at("cohesion_kpa").get<double>(), f->at("friction_angle_deg").get<double>(),
          f->at("residual_kpa").get<double>(), f->at("points").get<long long>());
    }
    put(o, "  (residual: each test's mean over the last tenth of the %s, the post-peak plateau)\n", tri ? "strain" : "displacement");
    int late = 0;
    for (const auto& c : r.at("tests")) late += c.contains("residual_after_peak") && c["residual_after_peak"] == false;
    if (late)
      put(o, "  %d of %zu tests peak in that last tenth: their residual is the end of a curve still rising, not a plateau\n", late,
          r.at("tests").size());
  }
  put(o, "wall time %.0f s\n", r.at("wall_time_s").get<double>());
  return o;
}

void print_soil_lab(const nlohmann::json& r) { std::fputs(soil_lab_text(r).c_str(), stdout); }

}  // namespace furrow::campaign
