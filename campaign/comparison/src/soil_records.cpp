#include "furrow/comparison/soil_records.hpp"

#include <algorithm>

namespace furrow::comparison {

namespace {
std::optional<double> json_number(const nlohmann::json& j, const char* key) {
  if (j.is_object() && j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return std::nullopt;
}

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
// A Mohr-Coulomb fit of the summary (`mohr_coulomb`, `mohr_coulomb_residual`), if it is there
// with its c and phi.
std::optional<TriaxialView::Fit> fit_at(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_object()) return std::nullopt;
  const auto& f = j[key];
  const auto c = json_number(f, "cohesion_kpa"), phi = json_number(f, "friction_angle_deg");
  if (!c || !phi) return std::nullopt;
  TriaxialView::Fit fit;
  fit.cohesion_kpa = *c;
  fit.friction_angle_deg = *phi;
  fit.residual_kpa = json_number(f, "residual_kpa");
  fit.cohesion_se_kpa = json_number(f, "cohesion_se_kpa");
  fit.points = static_cast<int>(json_number(f, "points").value_or(0));
  return fit;
}
}  // namespace

std::optional<double> number_at(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* at = &j;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return std::nullopt;
    at = &(*at)[k];
  }
  if (!at->is_number()) return std::nullopt;
  return at->get<double>();
}

std::vector<simlink::StrengthTrial> soil_trials(const store::SoilModel& m) {
  std::vector<simlink::StrengthTrial> out;
  if (!m.calibration.is_object() || !m.calibration.contains("trials") || !m.calibration["trials"].is_array()) return out;
  for (const auto& t : m.calibration["trials"]) {
    try {
      out.push_back(simlink::StrengthTrial::from_json(t));
    } catch (const std::exception&) {
      // not a trial this version can read: left out, as the page says nothing it cannot show
    }
  }
  return out;
}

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
      if (t.contains("residual_after_peak") && t["residual_after_peak"].is_boolean()) k.residual_after_peak = t["residual_after_peak"].get<bool>();
      k.final_volumetric_strain = json_number(t, "final_volumetric_strain");
      k.bonds_broken = json_number(t, "bonds_broken");
      k.servo_max_error = json_number(t, "servo_max_error");
      v.tests.push_back(k);
    }
  v.fit = fit_at(j, "mohr_coulomb");
  v.residual_fit = fit_at(j, "mohr_coulomb_residual");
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

}  // namespace furrow::comparison
