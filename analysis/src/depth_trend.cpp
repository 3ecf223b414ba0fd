#include "furrow/analysis/depth_trend.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace furrow::analysis {

double PowerLawFit::at(double depth) const { return coefficient * std::pow(depth, exponent); }

std::optional<PowerLawFit> fit_power_law(std::span<const double> depth, std::span<const double> draft) {
  if (depth.size() != draft.size())
    throw std::invalid_argument("fit_power_law: " + std::to_string(depth.size()) + " depths but " + std::to_string(draft.size()) +
                                " drafts");
  std::vector<double> x, y;
  for (std::size_t i = 0; i < depth.size(); ++i)
    if (std::isfinite(depth[i]) && depth[i] > 0 && std::isfinite(draft[i]) && draft[i] > 0)
      x.push_back(std::log(depth[i])), y.push_back(std::log(draft[i]));
  const double k = double(x.size());
  if (x.size() < 2) return std::nullopt;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
  mx /= k, my /= k;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  if (!(sxx > 0)) return std::nullopt;  // one depth, repeated
  PowerLawFit f;
  f.points = x.size();
  f.exponent = sxy / sxx;
  const double ln_a = my - f.exponent * mx;
  f.coefficient = std::exp(ln_a);
  if (x.size() > 2) {
    double ss = 0;
    for (std::size_t i = 0; i < x.size(); ++i) ss += std::pow(y[i] - ln_a - f.exponent * x[i], 2);
    f.exponent_se = std::sqrt(ss / (k - 2) / sxx);
  }
  return f;
}

}  // namespace furrow::analysis
