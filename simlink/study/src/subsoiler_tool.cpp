// The arc subsoiler as a closed triangle mesh, an STL tool placed at its working point, and a
// drawing of either as SVG (docs/subsoiler.md).
#include <algorithm>
#include <cmath>
#include <sstream>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/simlink/subsoiler.hpp"

namespace furrow::simlink {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct P2 {
  double x, z;
};

double cross2(P2 a, P2 b, P2 c) { return (b.x - a.x) * (c.z - a.z) - (b.z - a.z) * (c.x - a.x); }

// A solid made by extruding a band across y in [y0, y1]. The band's profile in the x-z plane is
// the strip between two polylines `lead` and `trail` of equal length (quads lead[k], lead[k+1],
// trail[k+1], trail[k]). Faces come out wound so that their normals point outwards.
void extrude_band(const std::vector<P2>& lead, const std::vector<P2>& trail, double y0, double y1,
                  std::vector<Triangle>& out) {
  const std::size_t n = lead.size();
  // Boundary, then orient it counter-clockwise in (x, z).
  std::vector<P2> ring(lead.begin(), lead.end());
  for (std::size_t k = n; k-- > 0;) ring.push_back(trail[k]);
  double area2 = 0;
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const P2 a = ring[k], b = ring[(k + 1) % ring.size()];
    area2 += a.x * b.z - b.x * a.z;
  }
  if (area2 < 0) std::reverse(ring.begin(), ring.end());
  auto at = [](P2 p, double y) { return Vec3{p.x, y, p.z}; };
  // Caps: a CCW triangle in (x, z) has its normal along -y, so it is the y0 face as is and the
  // y1 face reversed.
  auto cap = [&](P2 a, P2 b, P2 c) {
    if (cross2(a, b, c) < 0) std::swap(b, c);
    if (cross2(a, b, c) == 0) return;
    out.push_back({at(a, y0), at(b, y0), at(c, y0)});
    out.push_back({at(a, y1), at(c, y1), at(b, y1)});
  };
  for (std::size_t k = 0; k + 1 < n; ++k) {
    cap(lead[k], lead[k + 1], trail[k + 1]);
    cap(lead[k], trail[k + 1], trail[k]);
  }
  // Sides: for a CCW boundary edge p -> q the outward normal is (dz, 0, -dx).
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const P2 p = ring[k], q = ring[(k + 1) % ring.size()];
    if (p.x == q.x && p.z == q.z) continue;
    const Vec3 p0 = at(p, y0), q0 = at(q, y0), p1 = at(p, y1), q1 = at(q, y1);
    out.push_back({p0, q1, q0});
    out.push_back({p0, p1, q1});
  }
}

Vec3 lowest_vertex(const std::vector<Triangle>& tris) {
  Vec3 best{0, 0, std::numeric_limits<double>::infinity()};
  for (const auto& t : tris)
    for (const Vec3& v : {t.a, t.b, t.c})
      if (v.z < best.z || (v.z == best.z && v.x > best.x)) best = v;
  return best;
}

double positive_number(const JsonObject& o, std::string_view key, double fallback) {
  const double v = o.number_or(key, fallback);
  if (!(v > 0)) o.fail(key, "must be > 0");
  return v;
}

}  // namespace

nlohmann::json SubsoilerSpec::to_json() const {
  return {{"shank_thickness_m", shank_thickness_m}, {"shank_chord_m", shank_chord_m},
          {"arc_radius_m", arc_radius_m},           {"point_width_m", point_width_m},
          {"point_length_m", point_length_m},       {"point_thickness_m", point_thickness_m},
          {"point_rake_deg", point_rake_deg},       {"height_m", height_m},
          {"arc_segments", arc_segments}};
}

SubsoilerSpec SubsoilerSpec::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only({"shank_thickness_m", "shank_chord_m", "arc_radius_m", "point_width_m", "point_length_m",
          "point_thickness_m", "point_rake_deg", "height_m", "arc_segments"});
  SubsoilerSpec s;
  s.shank_thickness_m = positive_number(o, "shank_thickness_m", s.shank_thickness_m);
  s.shank_chord_m = positive_number(o, "shank_chord_m", s.shank_chord_m);
  s.arc_radius_m = positive_number(o, "arc_radius_m", s.arc_radius_m);
  s.point_width_m = positive_number(o, "point_width_m", s.point_width_m);
  s.point_length_m = positive_number(o, "point_length_m", s.point_length_m);
  s.point_thickness_m = positive_number(o, "point_thickness_m", s.point_thickness_m);
  s.point_rake_deg = o.number_or("point_rake_deg", s.point_rake_deg);
  if (!(s.point_rake_deg > 0 && s.point_rake_deg < 80)) o.fail("point_rake_deg", "must be in (0, 80) degrees");
  s.height_m = positive_number(o, "height_m", s.height_m);
  s.arc_segments = int(o.integer_in("arc_segments", s.arc_segments, 2, 1000));
  s.triangles();  // checks that the dimensions fit together
  return s;
}

std::vector<Triangle> SubsoilerSpec::triangles() const {
  const double a = point_rake_deg * kPi / 180.0;
  const double R = arc_radius_m, c = shank_chord_m;
  // Arc centre at the origin for now: the leading edge is C + R(-cos psi, -sin psi) for psi in
  // [0, 90deg - rake]: vertical at psi = 0, tangent at the rake angle at the bottom. The
  // trailing edge is the same arc at radius R + chord.
  const double psi1 = kPi / 2 - a;
  const double below = (R + point_thickness_m) * std::cos(a) + point_length_m * std::sin(a);
  const double straight = height_m - below;
  if (!(straight >= 0))
    throw Error("subsoiler: height_m " + std::to_string(height_m) + " is less than the arc and point need (" +
                std::to_string(below) + " m)");
  std::vector<P2> lead, trail;
  lead.push_back({-R, straight});
  trail.push_back({-R - c, straight});
  for (int k = 0; k <= arc_segments; ++k) {
    const double psi = psi1 * k / arc_segments;
    lead.push_back({-R * std::cos(psi), -R * std::sin(psi)});
    trail.push_back({-(R + c) * std::cos(psi), -(R + c) * std::sin(psi)});
  }
  std::vector<Triangle> tris;
  const double ts = 0.5 * shank_thickness_m, tp = 0.5 * point_width_m;
  extrude_band(lead, trail, -ts, ts, tris);
  // The point: from the shank's end face forward along the rake, its upper face flush with the
  // leading edge, its thickness towards the outside of the arc.
  const P2 p1 = lead.back();
  const P2 d{std::cos(a), -std::sin(a)}, out{-std::sin(a), -std::cos(a)};
  const double L = point_length_m, t = point_thickness_m;
  const std::vector<P2> up{p1, {p1.x + L * d.x, p1.z + L * d.z}};
  const std::vector<P2> low{{p1.x + t * out.x, p1.z + t * out.z}, {p1.x + L * d.x + t * out.x, p1.z + L * d.z + t * out.z}};
  extrude_band(up, low, -tp, tp, tris);
  // Working point (the lowest corner of the point) to the origin.
  const Vec3 w = lowest_vertex(tris);
  for (auto& tr : tris) {
    tr.a = tr.a - Vec3{w.x, 0, w.z};
    tr.b = tr.b - Vec3{w.x, 0, w.z};
    tr.c = tr.c - Vec3{w.x, 0, w.z};
  }
  return tris;
}

nlohmann::json ToolSpec::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  if (stl) {
    j["stl"] = stl->string();
    j["stl_scale"] = stl_scale;
    j["stl_yaw_deg"] = stl_yaw_deg;
    if (stl_working_point) j["stl_working_point_m"] = {stl_working_point->x, stl_working_point->y, stl_working_point->z};
  } else {
    j["subsoiler"] = subsoiler.to_json();
  }
  return j;
}

ToolSpec ToolSpec::from_json(const nlohmann::json& j, const std::string& where, const std::filesystem::path& base) {
  const JsonObject o(j, where);
  o.only({"stl", "stl_scale", "stl_yaw_deg", "stl_working_point_m", "subsoiler"});
  ToolSpec t;
  if (o.has("stl")) {
    std::filesystem::path p = o.string("stl");
    if (p.is_relative()) p = base / p;
    t.stl = p;
    t.stl_scale = positive_number(o, "stl_scale", 1.0);
    t.stl_yaw_deg = o.number_or("stl_yaw_deg", 0);
    if (o.has("stl_working_point_m")) {
      const auto& a = o.get("stl_working_point_m");
      if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
        o.fail("stl_working_point_m", "must be [x, y, z] in the STL's units after scaling (m)");
      t.stl_working_point = Vec3{a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
    }
    if (o.has("subsoiler")) o.fail("subsoiler", "give either stl or subsoiler, not both");
  } else if (o.has("subsoiler")) {
    t.subsoiler = SubsoilerSpec::from_json(o.get("subsoiler"), where + ": subsoiler");
  }
  return t;
}

std::vector<Triangle> ToolSpec::placed_triangles() const {
  if (!stl) return subsoiler.triangles();
  auto tris = read_stl(*stl, stl_scale);
  if (tris.empty()) throw Error(stl->string() + ": the STL has no triangles");
  const double yaw = stl_yaw_deg * kPi / 180.0, cy = std::cos(yaw), sy = std::sin(yaw);
  auto rot = [&](Vec3 v) { return Vec3{cy * v.x - sy * v.y, sy * v.x + cy * v.y, v.z}; };
  for (auto& t : tris) {
    t.a = rot(t.a);
    t.b = rot(t.b);
    t.c = rot(t.c);
  }
  const Vec3 w = stl_working_point ? rot(*stl_working_point) : lowest_vertex(tris);
  for (auto& t : tris) {
    t.a = t.a - w;
    t.b = t.b - w;
    t.c = t.c - w;
  }
  return tris;
}

std::string tool_svg(const std::vector<Triangle>& tris) {
  // Two views side by side, in millimetres: the side (x-z, travel to the right) and the front
  // (y-z, seen from ahead of the tool). Only faces turned towards the viewer are drawn.
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9, zmin = 1e9, zmax = -1e9;
  for (const auto& t : tris)
    for (const Vec3& v : {t.a, t.b, t.c}) {
      xmin = std::min(xmin, v.x), xmax = std::max(xmax, v.x);
      ymin = std::min(ymin, v.y), ymax = std::max(ymax, v.y);
      zmin = std::min(zmin, v.z), zmax = std::max(zmax, v.z);
    }
  const double mm = 1000, pad = 40, gap = 80;
  const double w_side = (xmax - xmin) * mm, w_front = (ymax - ymin) * mm, h = (zmax - zmin) * mm;
  const double W = pad + w_side + gap + w_front + pad, H = pad + h + pad + 20;
  std::ostringstream s;
  s.precision(5);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W
    << ' ' << H << "\" font-family=\"sans-serif\" font-size=\"14\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  auto face = [&](const Triangle& t, bool side) {
    const Vec3 n = cross(t.b - t.a, t.c - t.a);
    if (side ? !(n.y > 0) : !(n.x > 0)) return;
    s << "<path d=\"";
    int k = 0;
    for (const Vec3& v : {t.a, t.b, t.c}) {
      const double X = side ? pad + (v.x - xmin) * mm : pad + w_side + gap + (ymax - v.y) * mm;
      const double Y = pad + (zmax - v.z) * mm;
      s << (k++ ? " L" : "M") << X << ' ' << Y;
    }
    s << " Z\" fill=\"#9aa5b1\" stroke=\"#4a5560\" stroke-width=\"0.4\"/>\n";
  };
  for (const auto& t : tris) face(t, true);
  for (const auto& t : tris) face(t, false);
  const double base = pad + h;
  s << "<line x1=\"" << pad << "\" y1=\"" << base + 8 << "\" x2=\"" << pad + w_side << "\" y2=\"" << base + 8
    << "\" stroke=\"black\"/>\n";
  s << "<text x=\"" << pad << "\" y=\"" << base + 28 << "\">side view, travel to the right: " << std::lround(w_side)
    << " mm long, " << std::lround(h) << " mm high</text>\n";
  s << "<text x=\"" << pad + w_side + gap << "\" y=\"" << base + 28 << "\">front: " << std::lround(w_front)
    << " mm</text>\n";
  s << "</svg>\n";
  return s.str();
}

}  // namespace furrow::simlink
