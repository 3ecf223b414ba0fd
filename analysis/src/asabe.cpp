#include "furrow/analysis/asabe.hpp"

namespace furrow::analysis {

double AsabeD497::texture_factor() const {
  if (f_i) return *f_i;
  if (texture == "fine") return 1.0;
  if (texture == "coarse") return 0.45;
  return 0.70;
}

double AsabeD497::draft_n(double depth_mm, double speed_mps) const {
  const double s = speed_mps * 3.6;  // km/h
  return texture_factor() * (a + b * s + c * s * s) * tools * (depth_mm / 10.0);
}

nlohmann::json AsabeD497::to_json() const {
  return {{"texture", texture}, {"a", a}, {"b", b}, {"c", c}, {"f_i", texture_factor()},
          {"range_pct", range_pct}, {"tools", tools}};
}

}  // namespace furrow::analysis
