#pragma once
// Short texts the report gives wherever a comparison or a soil is named, spelled once for the
// pages, the chart labels, /api/summary and its CSV: the signed relative error and a calibrated
// soil model's readable label.
#include <string>

#include "furrow/store/soil_models.hpp"

namespace furrow::web {

// The signed relative error (simulated - field) / field, given in percent: "+21.7 %", "\u22124.5 %"
// (a minus sign, U+2212), "0.0 %" when it rounds to zero. Positive: the simulation is above the field.
std::string signed_pct(double pct, int decimals = 1);

// A pressure with three significant digits in the unit that fits: "850 Pa", "61.4 kPa",
// "126 kPa", "1.50 MPa".
std::string pressure_text(double pa);

// A calibrated soil model for a reader: its base preset, its law with the one unknown the
// calibration fitted, and the depth it was fitted at, e.g. "quick, cohesive 126 kPa, fitted at
// 220 mm" (a model stored before the law was recorded is cemented). The full name (with its
// hash) stays the model's key, shown beside it as a detail.
std::string soil_model_label(const store::SoilModel& m);

}  // namespace furrow::web
