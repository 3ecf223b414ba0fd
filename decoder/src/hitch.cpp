#include "furrow/decoder/hitch.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "furrow/common/json_file.hpp"

namespace furrow::decoder {
namespace {
double rad(double deg) { return deg * std::numbers::pi / 180.0; }
double det3(const Vec3& a, const Vec3& b, const Vec3& c) {
  return a.x * (b.y * c.z - b.z * c.y) - b.x * (a.y * c.z - a.z * c.y) + c.x * (a.y * b.z - a.z * b.y);
}
}  // namespace

HitchLinks HitchLinks::from_row(const HitchRow& r) {
  const double a = rad(r.top_link_angle_deg), b = rad(r.lower_link_angle_deg),
               g = rad(r.lower_link_convergence_deg);
  HitchLinks L;
  L.top = {std::cos(a), 0.0, std::sin(a)};
  // The left link sits at +y on the implement; converging toward the tractor moves it to -y.
  L.left = {std::cos(b) * std::cos(g), -std::cos(b) * std::sin(g), std::sin(b)};
  L.right = {std::cos(b) * std::cos(g), std::cos(b) * std::sin(g), std::sin(b)};
  return L;
}

Vec3 HitchLinks::implement_force(double t, double l, double r) const {
  return {t * top.x + l * left.x + r * right.x, t * top.y + l * left.y + r * right.y,
          t * top.z + l * left.z + r * right.z};
}

std::array<double, 3> HitchLinks::link_forces_for(const Vec3& f) const {
  // Cramer's rule on [top left right] * T = f.
  const double d = det3(top, left, right);
  if (std::abs(d) < 1e-12) return {NAN, NAN, NAN};
  return {det3(f, left, right) / d, det3(top, f, right) / d, det3(top, left, f) / d};
}

HitchGeometry HitchGeometry::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject root(j, where);
  root.only({"name", "description", "rows"});
  HitchGeometry g;
  g.name = root.string_or("name", "unnamed");
  const auto& arr = root.array("rows");
  if (arr.empty()) root.fail("rows", "no rows");
  for (std::size_t i = 0; i < arr.size(); ++i) {
    const JsonObject r = root.element("rows", i);
    r.only({"depth_setpoint_mm", "top_link_angle_deg", "lower_link_angle_deg",
            "lower_link_convergence_deg"});
    HitchRow row;
    row.depth_setpoint_mm = r.number("depth_setpoint_mm");
    row.top_link_angle_deg = r.number("top_link_angle_deg");
    row.lower_link_angle_deg = r.number("lower_link_angle_deg");
    row.lower_link_convergence_deg = r.number("lower_link_convergence_deg");
    for (const auto* key : {"top_link_angle_deg", "lower_link_angle_deg", "lower_link_convergence_deg"})
      if (std::abs(r.number(key)) >= 80.0) r.fail(key, "must be within +/-80 degrees");
    if (!g.rows.empty() && row.depth_setpoint_mm <= g.rows.back().depth_setpoint_mm)
      r.fail("depth_setpoint_mm", "rows must be in increasing depth order");
    if (std::abs(det3(HitchLinks::from_row(row).top, HitchLinks::from_row(row).left,
                      HitchLinks::from_row(row).right)) < 1e-9)
      r.fail("lower_link_convergence_deg",
             "the three links are coplanar at these angles: draft cannot be resolved");
    g.rows.push_back(row);
  }
  return g;
}

HitchGeometry HitchGeometry::load(const std::filesystem::path& path) {
  return from_json(read_json_file(path), path.string());
}

nlohmann::json HitchGeometry::to_json() const {
  nlohmann::json rows_j = nlohmann::json::array();
  for (const auto& r : rows)
    rows_j.push_back({{"depth_setpoint_mm", r.depth_setpoint_mm},
                      {"top_link_angle_deg", r.top_link_angle_deg},
                      {"lower_link_angle_deg", r.lower_link_angle_deg},
                      {"lower_link_convergence_deg", r.lower_link_convergence_deg}});
  return {{"name", name}, {"rows", rows_j}};
}

HitchRow HitchGeometry::at_depth(double d) const {
  if (d <= rows.front().depth_setpoint_mm) return {d, rows.front().top_link_angle_deg,
                                                   rows.front().lower_link_angle_deg,
                                                   rows.front().lower_link_convergence_deg};
  if (d >= rows.back().depth_setpoint_mm) return {d, rows.back().top_link_angle_deg,
                                                  rows.back().lower_link_angle_deg,
                                                  rows.back().lower_link_convergence_deg};
  const auto hi = std::upper_bound(rows.begin(), rows.end(), d, [](double v, const HitchRow& r) {
    return v < r.depth_setpoint_mm;
  });
  const auto lo = hi - 1;
  const double w = (d - lo->depth_setpoint_mm) / (hi->depth_setpoint_mm - lo->depth_setpoint_mm);
  auto lerp = [w](double a, double b) { return a + w * (b - a); };
  return {d, lerp(lo->top_link_angle_deg, hi->top_link_angle_deg),
          lerp(lo->lower_link_angle_deg, hi->lower_link_angle_deg),
          lerp(lo->lower_link_convergence_deg, hi->lower_link_convergence_deg)};
}

}  // namespace furrow::decoder
