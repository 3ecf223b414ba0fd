// The signed relative error and the soil model's label (furrow/web/report_text.hpp).
#include "furrow/web/report_text.hpp"

#include <cmath>

#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"

namespace furrow::web {

std::string signed_pct(double pct, int decimals) {
  if (!std::isfinite(pct)) return "n/a";
  const std::string digits = fmt(std::abs(pct), decimals);
  if (digits.find_first_not_of("0.") == std::string::npos) return digits + " %";  // rounds to zero: no sign
  return (pct > 0 ? "+" : "\u2212") + digits + " %";
}

std::string pressure_text(double pa) {
  if (!std::isfinite(pa)) return "n/a";
  if (pa == 0) return "0 Pa";
  // Rounded to three significant digits first, so that 999.7 kPa reads 1.00 MPa.
  const double a = std::abs(pa);
  const double step = std::pow(10.0, std::floor(std::log10(a)) - 2);
  const double r = std::round(a / step) * step;
  const double unit = r >= 1e6 ? 1e6 : r >= 1e3 ? 1e3 : 1.0;
  const double v = r / unit;
  const int decimals = v >= 100 - 1e-9 ? 0 : v >= 10 - 1e-9 ? 1 : 2;
  return std::string(pa < 0 ? "\u2212" : "") + fmt(v, decimals) + (unit == 1e6 ? " MPa" : unit == 1e3 ? " kPa" : " Pa");
}

std::string soil_model_label(const store::SoilModel& m) {
  return m.base_preset + ", " + (pages::cohesive_model(m) ? "cohesive " : "cemented ") + pressure_text(m.strength_pa) +
         ", fitted at " + depth_label(m.depth_setpoint_mm) + " mm";
}

}  // namespace furrow::web
