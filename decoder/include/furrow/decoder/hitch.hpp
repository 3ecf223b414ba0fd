#pragma once
// Three-point hitch statics: the axial forces of the top link and the two lower links ->
// the force the hitch applies to the implement; its forward part is the tool's draft.
//
// Axes: x forward (direction of travel), y to the left, z up. Each link's unit vector points
// from the implement's hitch point to the tractor's. A link in tension (positive force)
// pulls the implement toward the tractor.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::decoder {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

// Link angles at one depth set-point.
struct HitchRow {
  double depth_setpoint_mm = 0;
  double top_link_angle_deg = 0;          // to the horizontal; + when the tractor end is higher
  double lower_link_angle_deg = 0;        // to the horizontal; + when the tractor end is higher
  double lower_link_convergence_deg = 0;  // plan view; + when the links converge toward the tractor
};

// The three link directions, fixed for one run.
struct HitchLinks {
  Vec3 top, left, right;

  static HitchLinks from_row(const HitchRow& r);
  // Hitch force on the implement for the three link forces (top, left, right), N.
  Vec3 implement_force(double top_n, double left_n, double right_n) const;
  // The inverse: link forces that produce a given implement force (used by collector-sim).
  std::array<double, 3> link_forces_for(const Vec3& implement_force) const;
};

struct HitchGeometry {
  std::string name;
  std::vector<HitchRow> rows;  // sorted by depth

  static HitchGeometry from_json(const nlohmann::json& j, const std::string& where);
  static HitchGeometry load(const std::filesystem::path& path);
  static const HitchGeometry& builtin_default();
  static const std::string& builtin_default_json();
  nlohmann::json to_json() const;

  // Linear interpolation between rows, held constant outside the first and last.
  HitchRow at_depth(double depth_setpoint_mm) const;
  HitchLinks links_at(double depth_setpoint_mm) const { return HitchLinks::from_row(at_depth(depth_setpoint_mm)); }
};

}  // namespace furrow::decoder
