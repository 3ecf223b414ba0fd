#pragma once
// Rigid boundaries: plane walls, finite rectangles (soil-bin sides) and triangle meshes (tools),
// each translating with a prescribed velocity.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "furrow/dem/vec3.hpp"

namespace furrow::simlink {

// A plane (half-extents infinite) or a finite rectangle. Spheres touch its front side: the side
// the normal points to. A rectangle is centre + half_u * u + half_v * v.
struct Wall {
  std::string name;
  Vec3 point;                 // a point of the plane / the rectangle's centre, at time 0
  Vec3 normal{0, 0, 1};       // unit, towards the particles
  Vec3 u{1, 0, 0}, v{0, 1, 0};  // unit in-plane axes (rectangles)
  double half_u = std::numeric_limits<double>::infinity();
  double half_v = std::numeric_limits<double>::infinity();
  Vec3 velocity;              // prescribed translation velocity
  int material = 0;
  bool is_plane() const { return !(half_u < std::numeric_limits<double>::infinity()); }
};

// Where a sphere centred at p touches a wall in its current placement (offset added to the
// wall's point): the touch point, the unit normal from the wall to p and the distance along it
// (signed on the face: negative if p went behind the wall). Returns false if there is nothing
// within `reach` of p.
struct WallTouch {
  Vec3 point, normal;
  double distance = 0;
};
bool touch_wall(const Wall& w, Vec3 offset, Vec3 p, double reach, WallTouch& t);

struct Triangle {
  Vec3 a, b, c;
};

enum class Feature : int { face = 0, edge = 1, vertex = 2 };

// Closest point of triangle t to p; `feature` says whether it lies inside the face, on an edge
// or on a vertex (which the mesh contact uses to avoid counting one touch twice).
Vec3 closest_point_on_triangle(const Triangle& t, Vec3 p, Feature& feature);

struct TriangleMesh {
  std::string name;
  std::vector<Triangle> triangles;  // at time 0
  Vec3 velocity;
  Vec3 reference_point;  // moments are taken about this point (it moves with the mesh)
  int material = 0;
};

// Reads an STL file, ASCII or binary (detected by content, not by the first word alone, since
// many binary files start with "solid" too). Errors name the file and the line (ASCII) or the
// triangle (binary). `scale` multiplies coordinates (e.g. 0.001 for millimetres). The size
// is checked against kMaxStlTriangles before the file is read.
inline constexpr std::uint32_t kMaxStlTriangles = 2'000'000;  // a tool mesh needs thousands
std::vector<Triangle> read_stl(const std::filesystem::path& path, double scale = 1.0);
// Writes a binary STL (used by tests and to export generated tools).
void write_stl_binary(const std::filesystem::path& path, const std::vector<Triangle>& tris);

}  // namespace furrow::simlink
