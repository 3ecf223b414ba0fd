// Geometry: closest points on triangles, STL reading (ASCII and binary), the neighbour search
// against brute force with radii 3:1.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "furrow/common/error.hpp"
#include "furrow/dem/geometry.hpp"
#include "furrow/dem/scene.hpp"
#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

TEST(Geometry, ClosestPointFeatures) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  Feature f;
  Vec3 q = closest_point_on_triangle(t, {0.2, 0.2, 1}, f);
  EXPECT_EQ(f, Feature::face);
  EXPECT_NEAR(norm(q - Vec3{0.2, 0.2, 0}), 0, 1e-15);
  q = closest_point_on_triangle(t, {0.5, -1, 0.3}, f);
  EXPECT_EQ(f, Feature::edge);
  EXPECT_NEAR(norm(q - Vec3{0.5, 0, 0}), 0, 1e-15);
  q = closest_point_on_triangle(t, {-1, -1, 0}, f);
  EXPECT_EQ(f, Feature::vertex);
  EXPECT_NEAR(norm(q), 0, 1e-15);
  q = closest_point_on_triangle(t, {1, 1, 0}, f);
  EXPECT_EQ(f, Feature::edge);
  EXPECT_NEAR(norm(q - Vec3{0.5, 0.5, 0}), 0, 1e-15);
}

TEST(Geometry, StlAsciiAndBinaryRoundTrip) {
  const std::vector<Triangle> tris{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {0, 1, 0}}};
  const auto bin = temp_path("rt.stl");
  write_stl_binary(bin, tris);
  const auto back = read_stl(bin, 2.0);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].b.x, 2.0);
  const auto ascii = read_stl(std::filesystem::path(FURROW_SIMLINK_SCENES) / "floor.stl", 0.001);
  ASSERT_EQ(ascii.size(), 2u);
  EXPECT_DOUBLE_EQ(ascii[0].b.x, 0.1);
}

TEST(Geometry, StlErrorsNameTheLine) {
  const auto p = temp_path("bad2.stl");
  {
    std::ofstream f(p);
    f << "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n";
  }
  try {
    read_stl(p);
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad2.stl:6:"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(p);
    f << "this is not an stl\n";
  }
  EXPECT_THROW(read_stl(p), furrow::Error);
}

TEST(Geometry, RectangleWallTouchesFaceAndEdge) {
  Wall w;
  w.point = {0, 0, 0};
  w.normal = {0, 0, 1};
  w.u = {1, 0, 0};
  w.v = {0, 1, 0};
  w.half_u = w.half_v = 1;
  WallTouch t;
  ASSERT_TRUE(touch_wall(w, {}, {0.5, 0.5, 0.1}, 0.2, t));
  EXPECT_DOUBLE_EQ(t.distance, 0.1);
  ASSERT_TRUE(touch_wall(w, {}, {1.1, 0, 0.1}, 0.2, t));  // beyond the edge: touches the edge
  EXPECT_NEAR(t.distance, std::sqrt(0.02), 1e-15);
  EXPECT_FALSE(touch_wall(w, {}, {0.5, 0.5, -0.5}, 0.2, t));  // far behind: free
}

TEST(NeighbourSearch, FindsEveryContactWithRadiiThreeToOne) {
  // Undamped contacts, so "normal force > 0" is exactly "overlap > 0"; compare the engine's
  // count with brute force over all pairs while the spheres fall and pile up.
  World w = one_material_world(contact(4e5, 3.5e5, 0.5, 0.0, 0.0), 2760);
  w.set_gravity({0, 0, -9.81});
  add_soil_bin(w, "bin", {0, 0, 0}, {0.1, 0.1, 0.4}, 0, true);
  BlockSpec b;
  b.lo = {0, 0, 0};
  b.hi = {0.1, 0.1, 0.4};
  b.radius_min_m = 0.003;
  b.radius_max_m = 0.009;
  b.seed = 5;
  b.velocity = {0, 0, -3};
  const auto n = add_block(w, b);
  EXPECT_GT(n, 300u);
  w.set_time_step(1e-5);
  for (int round = 0; round < 6; ++round) {
    w.step(1000);
    const auto& p = w.particles();
    std::size_t brute = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double d = norm(Vec3{p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]});
        if (d < p.radius[i] + p.radius[j]) ++brute;
      }
    EXPECT_EQ(w.contacts().spheres, brute) << "after " << w.steps_done() << " steps";
  }
  EXPECT_GT(w.contacts().spheres, 50u);
  EXPECT_GT(w.neighbours().builds(), 3u);
}

namespace {

// Time of the first force on a boundary moving at 1 m/s toward a sphere at rest, 21.3 mm
// away; the lists start without the boundary (the gap is more than any skin used here).
double first_touch_time(bool mesh, double boundary_skin_m) {
  World w = one_material_world(contact(4e5, 3.5e5, 0.5, 0.0, 0.0), 2760);
  const double r = 0.005, gap = 0.0213, v = 1.0, dt = 1e-5;
  SphereSpec s;
  s.radius = r;
  w.add_sphere(s);
  int id = -1;
  if (mesh) {
    // A square in the plane x = r + gap, its normal facing the sphere.
    const double x = r + gap, h = 0.05;
    TriangleMesh m;
    m.name = "plate";
    m.triangles = {Triangle{{x, -h, -h}, {x, h, h}, {x, h, -h}}, Triangle{{x, -h, -h}, {x, -h, h}, {x, h, h}}};
    m.velocity = {-v, 0, 0};
    id = w.add_mesh(m);
  } else {
    Wall p = plane("plate", {r + gap, 0, 0}, {-1, 0, 0});
    p.velocity = {-v, 0, 0};
    id = w.add_wall(p);
  }
  w.set_boundary_skin(boundary_skin_m);
  w.set_time_step(dt);
  for (int step = 1; step <= 4000; ++step) {
    w.step(1);
    const Vec3 f = mesh ? w.boundaries().mesh_load(id).force : w.boundaries().wall_load(id).force;
    if (norm(f) > 0) return w.time();
  }
  return -1;
}

}  // namespace

TEST(NeighbourSearch, AMovingWallOrMeshTouchesASphereAtRestOnTimeWhateverItsSkin) {
  // The boundary closes the 21.3 mm gap at t = gap / v = 0.0213 s while the sphere stays put, so
  // only the boundary's own motion can trigger the rebuild that lists it: a criterion that
  // counted sphere motion alone would never list it, and one with too loose an allowance would
  // list it late. Tolerance: the first step after the boundary arrives, plus one step for the
  // overlap to turn positive in floating point.
  const double dt = 1e-5, arrive = 0.0213;
  for (bool mesh : {false, true})
    for (double skin : {0.0, 0.004, 0.010}) {
      const double t = first_touch_time(mesh, skin);
      EXPECT_GE(t, arrive - 1e-12) << (mesh ? "mesh" : "wall") << ", boundary skin " << skin;
      EXPECT_LE(t, arrive + 2 * dt) << (mesh ? "mesh" : "wall") << ", boundary skin " << skin;
    }
}
