#include "furrow/dem/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "furrow/common/budget.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"

namespace furrow::simlink {

bool touch_wall(const Wall& w, Vec3 offset, Vec3 p, double reach, WallTouch& t) {
  const Vec3 c = w.point + offset;
  const Vec3 d = p - c;
  const double s = dot(d, w.normal);
  // One-sided: a centre more than `reach` behind the face is not held by it (so the outside of a
  // bin wall does not pull particles in); a centre slightly behind is pushed back out.
  if (s < -reach || s >= reach) return false;
  if (!w.is_plane()) {
    const double pu = dot(d, w.u), pv = dot(d, w.v);
    const double cu = std::clamp(pu, -w.half_u, w.half_u), cv = std::clamp(pv, -w.half_v, w.half_v);
    if (cu != pu || cv != pv) {
      // Beyond the rectangle's border: touch its edge or corner from the front side only.
      if (s < 0) return false;
      t.point = c + cu * w.u + cv * w.v;
      const Vec3 e = p - t.point;
      t.distance = norm(e);
      if (t.distance >= reach || t.distance == 0) return false;
      t.normal = (1.0 / t.distance) * e;
      return true;
    }
  }
  t.point = p - s * w.normal;
  t.normal = w.normal;
  t.distance = s;
  return true;
}

// Ericson's region test (Real-Time Collision Detection, 5.1.5), written out here.
Vec3 closest_point_on_triangle(const Triangle& t, Vec3 p, Feature& feature) {
  const Vec3 ab = t.b - t.a, ac = t.c - t.a, ap = p - t.a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) { feature = Feature::vertex; return t.a; }
  const Vec3 bp = p - t.b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) { feature = Feature::vertex; return t.b; }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    feature = Feature::edge;
    return t.a + (d1 / (d1 - d3)) * ab;
  }
  const Vec3 cp = p - t.c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) { feature = Feature::vertex; return t.c; }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    feature = Feature::edge;
    return t.a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    feature = Feature::edge;
    return t.b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (t.c - t.b);
  }
  feature = Feature::face;
  const double denom = 1.0 / (va + vb + vc);
  return t.a + (vb * denom) * ab + (vc * denom) * ac;
}

namespace {

std::vector<Triangle> read_ascii_stl(const std::string& text, const std::string& file, double scale) {
  std::vector<Triangle> tris;
  std::istringstream in(text);
  std::string line;
  std::size_t lineno = 0;
  Vec3 verts[3];
  int nv = 0;
  bool in_facet = false, in_loop = false, saw_solid = false, saw_end = false;
  auto fail = [&](const std::string& what) {
    throw Error(file + ":" + std::to_string(lineno) + ": STL: " + what);
  };
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    if (word == "solid") {
      if (saw_solid) fail("second 'solid'");
      saw_solid = true;
    } else if (word == "facet") {
      if (!saw_solid || in_facet) fail("unexpected 'facet'");
      in_facet = true;
      nv = 0;
    } else if (word == "outer") {
      if (!in_facet || in_loop) fail("unexpected 'outer loop'");
      in_loop = true;
    } else if (word == "vertex") {
      if (!in_loop) fail("'vertex' outside a loop");
      if (nv >= 3) fail("more than three vertices in a facet");
      double x, y, z;
      if (!(ls >> x >> y >> z)) fail("vertex needs three numbers");
      std::string extra;
      if (ls >> extra) fail("unexpected '" + extra + "' after vertex");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) fail("non-finite vertex");
      verts[nv++] = {x * scale, y * scale, z * scale};
    } else if (word == "endloop") {
      if (!in_loop) fail("unexpected 'endloop'");
      if (nv != 3) fail("facet has " + std::to_string(nv) + " vertices, expected 3");
      in_loop = false;
    } else if (word == "endfacet") {
      if (!in_facet || in_loop) fail("unexpected 'endfacet'");
      tris.push_back({verts[0], verts[1], verts[2]});
      in_facet = false;
    } else if (word == "endsolid") {
      if (in_facet) fail("'endsolid' inside a facet");
      saw_end = true;
      break;
    } else {
      fail("unexpected '" + word + "'");
    }
  }
  if (!saw_solid) throw Error(file + ": STL: no 'solid' line");
  if (!saw_end) throw Error(file + ":" + std::to_string(lineno) + ": STL: missing 'endsolid'");
  return tris;
}

}  // namespace

std::vector<Triangle> read_stl(const std::filesystem::path& path, double scale) {
  const std::string file = path.string();
  // The size and the header first: a binary STL says how many triangles it holds, and a file
  // far larger than any tool mesh is refused before a byte of it is read into memory.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(file + ": cannot read STL: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(file + ": cannot open STL for reading");
  char head[84] = {};
  in.read(head, sizeof head);
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got >= 84) {
    std::uint32_t count;
    std::memcpy(&count, head + 80, 4);
    if (size == 84 + 50ull * count) {
      if (count > kMaxStlTriangles)
        throw Error(file + ": binary STL of " + std::to_string(count) + " triangles; furrow reads at most " +
                    std::to_string(kMaxStlTriangles) + " (a tool mesh needs thousands: simplify it)");
      check_allocation(file, "triangles", double(count), sizeof(Triangle));
      std::vector<Triangle> tris(count);
      float f[12];
      char rec[50];
      for (std::uint32_t k = 0; k < count; ++k) {
        if (!in.read(rec, sizeof rec)) throw Error(file + ": binary STL: cannot read triangle " + std::to_string(k));
        std::memcpy(f, rec, sizeof f);
        for (int q = 3; q < 12; ++q)
          if (!std::isfinite(f[q]))
            throw Error(file + ": binary STL: triangle " + std::to_string(k) + " has a non-finite vertex");
        auto v = [&](int o) { return Vec3{f[o] * scale, f[o + 1] * scale, f[o + 2] * scale}; };
        tris[k] = {v(3), v(6), v(9)};
      }
      return tris;
    }
  }
  const std::string start(head, got);
  const auto first = start.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || start.compare(first, 5, "solid") != 0)
    throw Error(file + ": not an STL file (not ASCII 'solid ...' and the size does not match a binary STL)");
  // An ASCII facet takes about 250 bytes: the same triangle limit as a size.
  if (size > 256ull * kMaxStlTriangles)
    throw Error(file + ": ASCII STL of " + format_bytes(double(size)) + " is larger than furrow reads (" +
                format_bytes(256.0 * kMaxStlTriangles) + ", about " + std::to_string(kMaxStlTriangles) +
                " triangles); simplify the mesh or save it as binary STL");
  return read_ascii_stl(read_text_file(path), file, scale);
}

void write_stl_binary(const std::filesystem::path& path, const std::vector<Triangle>& tris) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path.string() + ": cannot open for writing");
  char header[80] = "furrow binary STL";
  out.write(header, 80);
  const auto n = static_cast<std::uint32_t>(tris.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : tris) {
    const Vec3 nn = cross(t.b - t.a, t.c - t.a);
    const double l = norm(nn);
    const Vec3 u = l > 0 ? (1.0 / l) * nn : Vec3{};
    const float f[12] = {float(u.x), float(u.y), float(u.z), float(t.a.x), float(t.a.y), float(t.a.z),
                         float(t.b.x), float(t.b.y), float(t.b.z), float(t.c.x), float(t.c.y), float(t.c.z)};
    out.write(reinterpret_cast<const char*>(f), sizeof f);
    const std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
  if (!out) throw Error(path.string() + ": write failed");
}

}  // namespace furrow::simlink
