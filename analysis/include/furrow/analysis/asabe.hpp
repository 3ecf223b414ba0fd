#pragma once
// ASABE D497 implement draft: D = F_i (A + B S + C S^2) W T, S in km/h, T in cm, D in N
// (parameters from Harrigan & Rotz 1995; the subsoiler row as recalled on the reference sheet,
// hence configurable), with its stated range of +/- range_pct. A third line beside field and
// simulation, from the standard alone.
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace furrow::analysis {

struct AsabeD497 {
  std::string texture = "medium";   // fine (F_i 1.0), medium (0.70), coarse (0.45)
  double a = 226, b = 0, c = 1.8;
  std::optional<double> f_i;        // overrides the texture's factor
  double range_pct = 50;
  int tools = 1;                    // W
  double texture_factor() const;
  double draft_n(double depth_mm, double speed_mps) const;
  double low_n(double depth_mm, double speed_mps) const { return draft_n(depth_mm, speed_mps) * (1 - range_pct / 100); }
  double high_n(double depth_mm, double speed_mps) const { return draft_n(depth_mm, speed_mps) * (1 + range_pct / 100); }
  nlohmann::json to_json() const;
};

}  // namespace furrow::analysis
