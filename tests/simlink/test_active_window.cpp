// The active window (active_window.hpp, docs/dem-model.md "The active window"): a blade driven
// along a small bed; the spheres beyond its reach are held exactly where they are, activated as
// it comes; off changes nothing; a restart and the thread count change nothing.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>

#include "furrow/common/error.hpp"
#include "furrow/h5/h5.hpp"
#include "helpers.hpp"

namespace furrow::simlink::test {
namespace {

constexpr double kLength = 0.36, kWidth = 0.06;  // m, the bed's box (open top)
constexpr double kPitch = 0.01;                   // lattice pitch of the pour
constexpr double kBladeX = 0.02;                  // the blade's face at t = 0
constexpr double kSpeed = 1.0;                    // m/s, the blade's travel

// Spheres of radii 4-4.5 mm poured from a jittered lattice into the box and settled with local
// damping: a bed of `layers` x 36 x 6 spheres, the same every time. With a blade (a vertical
// plate across the bed, 25 mm into it) standing still in front of it.
struct Bed {
  World w;
  int blade = -1;
};

Bed blade_bed(int layers, std::int64_t settle_steps) {
  Bed b{one_material_world(contact(1e5, 8e4, 0.5, 0.3, 0.3)), -1};
  World& w = b.w;
  w.set_gravity({0, 0, -9.81});
  w.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  w.add_wall(plane("x0", {0, 0, 0}, {1, 0, 0}));
  w.add_wall(plane("x1", {kLength, 0, 0}, {-1, 0, 0}));
  w.add_wall(plane("y0", {0, 0, 0}, {0, 1, 0}));
  w.add_wall(plane("y1", {0, kWidth, 0}, {0, -1, 0}));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> radius(0.004, 0.0045), jitter(-0.0004, 0.0004);
  const int nx = int(kLength / kPitch), ny = int(kWidth / kPitch);
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        SphereSpec s;
        s.radius = radius(rng);
        s.position = {(i + 0.5) * kPitch + jitter(rng), (j + 0.5) * kPitch + jitter(rng), 0.006 + k * kPitch};
        w.add_sphere(s);
      }
  // The blade: its lower edge 25 mm below the top of the pour, its face at kBladeX, behind the
  // bed's first column (it starts in the gap at the x0 wall and ploughs from there).
  const double top = 0.006 + (layers - 1) * kPitch, z0 = top - 0.025, z1 = top + 0.05;
  TriangleMesh blade;
  blade.name = "blade";
  const double x = kBladeX - 0.015;  // the face, thin: the front triangle pair is what pushes
  blade.triangles = {{{x, -0.01, z0}, {x, kWidth + 0.01, z0}, {x, kWidth + 0.01, z1}},
                     {{x, -0.01, z0}, {x, kWidth + 0.01, z1}, {x, -0.01, z1}}};
  blade.reference_point = {x, 0.5 * kWidth, z0};
  b.blade = w.add_mesh(blade);
  w.set_time_step(0.3 * w.stable_time_step());
  w.step(settle_steps / 2);
  w.set_local_damping(0.7);
  w.step(settle_steps / 2);
  w.set_local_damping(0);
  return b;
}

ActiveWindowRule window(int mesh, double reach_m = 0.04) {
  ActiveWindowRule r;
  r.enabled = true;
  r.mesh = mesh;
  r.reach_m = reach_m;
  r.update_m = 0.005;
  r.settle_speed_mps = 0.05;
  return r;
}

double blade_x(const Bed& b) { return kBladeX - 0.015 + b.w.boundaries().mesh_offset(b.blade).x; }

TEST(ActiveWindow, HeldSpheresNeverMoveAndTheBladeNeverTouchesOne) {
  Bed b = blade_bed(4, 20000);
  World& w = b.w;
  ActiveWindowRule rule = window(b.blade);
  rule.settle_speed_mps = 1.0;  // every sphere beyond the reach is held at each evaluation
  w.set_active_window(rule);
  w.set_mesh_velocity(b.blade, {kSpeed, 0, 0});
  const std::int64_t steps = std::int64_t(0.15 / kSpeed / w.time_step());  // 15 cm of travel
  const std::size_t n = w.num_particles();
  std::vector<Vec3> before(n);
  std::vector<char> held(n);
  std::size_t held_checks = 0, far_ahead_moved = 0;
  for (std::int64_t s = 0; s < steps; ++s) {
    for (std::size_t id = 0; id < n; ++id) {
      before[id] = w.sphere(std::int64_t(id)).position;
      held[id] = w.resting().at(w.index_of(std::int64_t(id)));
    }
    w.step(1);
    const double face = blade_x(b);
    for (std::size_t id = 0; id < n; ++id) {
      const auto i = std::int64_t(id);
      const SphereState st = w.sphere(i);
      const bool still_held = w.resting().at(w.index_of(i));
      if (held[id] && still_held) {  // held through the whole step: exactly where it was
        ++held_checks;
        EXPECT_EQ(st.position.x, before[id].x);
        EXPECT_EQ(st.position.y, before[id].y);
        EXPECT_EQ(st.position.z, before[id].z);
        EXPECT_EQ(norm(st.velocity), 0.0);
      }
      // The blade (a plane across the bed) never reaches a held sphere ahead of it: the reach is
      // 8 updates.
      if (still_held && st.position.x > face) {
        EXPECT_GT(st.position.x - face, st.radius);
      }
      // Ahead of the reach (with the margin of the cells and an update), every sphere is held.
      if (s > 0 && st.position.x > face + 0.065 && !still_held) ++far_ahead_moved;
    }
  }
  EXPECT_EQ(far_ahead_moved, 0u);
  EXPECT_GT(held_checks, steps * std::int64_t(n) / 3);  // most of the bed is held most of the time
  EXPECT_GT(w.active_window().activations(), 50u);       // the window moved with the blade
  EXPECT_GT(w.active_window().holds(), w.active_window().activations());
  EXPECT_GE(w.active_window().evaluations(), 29);  // 15 cm / 5 mm
}

TEST(ActiveWindow, SpheresMoveOnceTheBladeComes) {
  Bed b = blade_bed(4, 20000);
  World& w = b.w;
  w.set_active_window(window(b.blade));
  w.set_mesh_velocity(b.blade, {kSpeed, 0, 0});
  w.step(1);
  // A sphere in the top layer 12 cm ahead: held now, pushed once the blade has come 12 cm.
  std::int64_t target = -1;
  for (std::size_t id = 0; id < w.num_particles(); ++id) {
    const SphereState s = w.sphere(std::int64_t(id));
    if (std::abs(s.position.x - 0.14) < 0.006 && std::abs(s.position.y - 0.03) < 0.01 &&
        (target < 0 || s.position.z > w.sphere(target).position.z))
      target = std::int64_t(id);
  }
  ASSERT_GE(target, 0);
  ASSERT_TRUE(w.resting().at(w.index_of(target)));
  const Vec3 start = w.sphere(target).position;
  w.step(std::int64_t(0.13 / kSpeed / w.time_step()));
  EXPECT_FALSE(w.resting().at(w.index_of(target)));
  EXPECT_GT(norm(w.sphere(target).position - start), 0.002);  // pushed along by the blade
}

TEST(ActiveWindow, OffChangesNothing) {
  Bed a = blade_bed(3, 6000);
  Bed c = a;
  ActiveWindowRule off = window(c.blade);
  off.enabled = false;
  c.w.set_active_window(off);
  for (Bed* b : {&a, &c}) {
    b->w.set_mesh_velocity(b->blade, {kSpeed, 0, 0});
    b->w.step(3000);
  }
  EXPECT_EQ(c.w.resting().count(), 0u);
  EXPECT_EQ(c.w.active_window().evaluations(), 0);
  for (std::size_t id = 0; id < a.w.num_particles(); ++id) {
    const auto i = std::int64_t(id);
    EXPECT_EQ(a.w.sphere(i).position.x, c.w.sphere(i).position.x);
    EXPECT_EQ(a.w.sphere(i).position.z, c.w.sphere(i).position.z);
    EXPECT_EQ(a.w.sphere(i).velocity.x, c.w.sphere(i).velocity.x);
  }
  EXPECT_EQ(a.w.boundaries().mesh_load(a.blade).force.x, c.w.boundaries().mesh_load(c.blade).force.x);
}

TEST(ActiveWindow, ARestartContinuesBitIdentically) {
  Bed b = blade_bed(3, 6000);
  b.w.set_active_window(window(b.blade));
  b.w.set_mesh_velocity(b.blade, {kSpeed, 0, 0});
  b.w.step(std::int64_t(0.033 / kSpeed / b.w.time_step()));  // between two of the window's updates
  ASSERT_GT(b.w.resting().count(), 0u);
  const auto path = temp_path("active_window_restart.h5");
  {
    h5::File f(path, h5::File::Mode::create_truncate);
    b.w.save_checkpoint(f.root().create_group("checkpoint"));
  }
  Bed again = blade_bed(3, 0);  // the same set-up; its state is replaced by the checkpoint
  again.w.set_active_window(window(again.blade));
  again.w.set_mesh_velocity(again.blade, {kSpeed, 0, 0});
  {
    h5::File f(path, h5::File::Mode::read_only);
    again.w.load_checkpoint(f.root().open_group("checkpoint"));
  }
  EXPECT_EQ(again.w.resting().count(), b.w.resting().count());
  const std::int64_t more = std::int64_t(0.05 / kSpeed / b.w.time_step());
  b.w.step(more);
  again.w.step(more);
  EXPECT_EQ(again.w.active_window().activations(), b.w.active_window().activations());
  EXPECT_EQ(again.w.active_window().evaluations(), b.w.active_window().evaluations());
  for (std::size_t id = 0; id < b.w.num_particles(); ++id) {
    const auto i = std::int64_t(id);
    EXPECT_EQ(again.w.sphere(i).position.x, b.w.sphere(i).position.x);
    EXPECT_EQ(again.w.sphere(i).position.z, b.w.sphere(i).position.z);
    EXPECT_EQ(again.w.resting().at(again.w.index_of(i)), b.w.resting().at(b.w.index_of(i)));
  }
  EXPECT_EQ(again.w.boundaries().mesh_load(again.blade).force.x, b.w.boundaries().mesh_load(b.blade).force.x);
}

TEST(ActiveWindow, TheThreadCountChangesNothing) {
  // Over 2048 spheres (10 layers of 216), so the force loops run on two threads.
  const int saved = omp_get_max_threads();
  std::vector<Vec3> end[2];
  std::size_t activations[2] = {0, 0}, held[2] = {0, 0};
  double draft[2] = {0, 0};
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    Bed b = blade_bed(10, 4000);
    ASSERT_GE(b.w.num_particles(), 2048u);
    b.w.set_active_window(window(b.blade));
    b.w.set_mesh_velocity(b.blade, {kSpeed, 0, 0});
    b.w.step(std::int64_t(0.03 / kSpeed / b.w.time_step()));
    activations[t] = b.w.active_window().activations();
    held[t] = b.w.resting().count();
    draft[t] = b.w.boundaries().mesh_load(b.blade).force.x;
    for (std::size_t id = 0; id < b.w.num_particles(); ++id) end[t].push_back(b.w.sphere(std::int64_t(id)).position);
  }
  omp_set_num_threads(saved);
  EXPECT_GT(activations[0], 0u);
  EXPECT_GT(held[0], 0u);
  EXPECT_EQ(activations[0], activations[1]);
  EXPECT_EQ(held[0], held[1]);
  EXPECT_EQ(draft[0], draft[1]);
  for (std::size_t k = 0; k < end[0].size(); ++k) {
    EXPECT_EQ(end[0][k].x, end[1][k].x);
    EXPECT_EQ(end[0][k].z, end[1][k].z);
  }
}

TEST(ActiveWindow, BadRulesAreRefused) {
  Bed b = blade_bed(1, 0);
  ActiveWindowRule r = window(b.blade);
  r.mesh = 3;
  EXPECT_THROW(b.w.set_active_window(r), Error);  // no such mesh
  r = window(b.blade);
  r.reach_m = 0.01;  // less than four updates of 5 mm
  EXPECT_THROW(b.w.set_active_window(r), Error);
  RestingRule rest;
  rest.enabled = true;
  b.w.set_resting(rest);
  EXPECT_THROW(b.w.set_active_window(window(b.blade)), Error);  // exclusive with resting regions
}

}  // namespace
}  // namespace furrow::simlink::test
