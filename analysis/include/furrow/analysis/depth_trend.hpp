#pragma once
// The depth trend of the draft: draft = a d^n, fitted by least squares of ln draft on ln d over
// the depths that have a value (the field's mean per depth, a simulated soil's mean per depth).
// n says how fast the draft grows with depth: 1 in proportion, 2 as its square (issue 38: the
// demo's field about 1.8, the cemented DEM soil about 0.75).
#include <cstddef>
#include <optional>
#include <span>

namespace furrow::analysis {

struct PowerLawFit {
  double exponent = 0;     // n
  double coefficient = 0;  // a: the fitted draft at d = 1 in the depth's unit (N at 1 m for d in metres)
  std::size_t points = 0;  // the depths fitted
  // n's standard error from the scatter of ln draft about the line (points - 2 degrees of
  // freedom); none with two depths, which the line passes through exactly.
  std::optional<double> exponent_se;
  // The fitted draft at depth d.
  double at(double depth) const;
};

// Points whose depth or draft is not finite and > 0 (a logarithm needs it) are left out; nullopt
// when fewer than two distinct depths remain. With two depths n = ln(D2 / D1) / ln(d2 / d1).
// Throws std::invalid_argument when the two spans differ in length.
std::optional<PowerLawFit> fit_power_law(std::span<const double> depth, std::span<const double> draft);

}  // namespace furrow::analysis
