// The parallel bond's parameters as JSON: its one reader, with one set of defaults and checks,
// for scene files and presets alike (the contact law's reader is in its header).
#include "furrow/dem/parallel_bond.hpp"

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/common/json_file.hpp"

namespace furrow::simlink {
namespace {

void only(const JsonObject& o, std::initializer_list<std::string_view> own, std::initializer_list<std::string_view> also) {
  std::vector<std::string_view> keys(own);
  keys.insert(keys.end(), also.begin(), also.end());
  o.only(keys);
}

}  // namespace

ParallelBondModel ParallelBondModel::from_json(const JsonObject& o, std::initializer_list<std::string_view> also_allowed) {
  only(o, {"radius_multiplier", "stiffness_rule", "normal_stiffness_pa_per_m", "shear_stiffness_pa_per_m",
           "normal_strength_pa", "shear_strength_pa", "rupture_moisture_by_mass"},
       also_allowed);
  ParallelBondModel m;
  m.radius_multiplier = o.number_or("radius_multiplier", 1.0);
  if (!(m.radius_multiplier > 0)) o.fail("radius_multiplier", "must be > 0");
  const std::string rule = o.string_or("stiffness_rule", "given");
  if (rule != "given" && rule != "contact")
    o.fail("stiffness_rule", "must be \"given\" (the two stiffnesses below) or \"contact\" (as stiff as the pair's contact)");
  m.stiffness_from_contact = rule == "contact";
  if (m.stiffness_from_contact) {
    for (const char* k : {"normal_stiffness_pa_per_m", "shear_stiffness_pa_per_m"})
      if (o.has(k)) o.fail(k, "is set by the rule with \"stiffness_rule\": \"contact\" (kn / A, ks / A): leave it out");
  } else {
    m.normal_stiffness_pa_per_m = o.positive("normal_stiffness_pa_per_m");
    m.shear_stiffness_pa_per_m = o.positive("shear_stiffness_pa_per_m");
  }
  m.normal_strength_pa = o.positive("normal_strength_pa");
  m.shear_strength_pa = o.positive("shear_strength_pa");
  m.rupture_moisture_by_mass = o.number_or("rupture_moisture_by_mass", 0);
  if (!(m.rupture_moisture_by_mass >= 0 && m.rupture_moisture_by_mass < 1))
    o.fail("rupture_moisture_by_mass", "must be in [0, 1) (mass of water over mass of solid; 0: no rupture)");
  return m;
}

nlohmann::json ParallelBondModel::to_json() const {
  nlohmann::json j = {{"radius_multiplier", radius_multiplier},
                      {"normal_strength_pa", normal_strength_pa},
                      {"shear_strength_pa", shear_strength_pa}};
  // The rule is written only when set, so a bed's hash (and its cache) is what it was before it.
  if (stiffness_from_contact) {
    j["stiffness_rule"] = "contact";
  } else {
    j["normal_stiffness_pa_per_m"] = normal_stiffness_pa_per_m;
    j["shear_stiffness_pa_per_m"] = shear_stiffness_pa_per_m;
  }
  // Written only when set, so a bed's hash (and its cache) is what it was before the option.
  if (rupture_moisture_by_mass > 0) j["rupture_moisture_by_mass"] = rupture_moisture_by_mass;
  return j;
}

}  // namespace furrow::simlink
