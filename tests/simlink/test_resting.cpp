// Resting regions (world.hpp RestingRule, docs/dem-model.md "Resting regions"): a settled bed
// comes to rest and costs nothing; nothing changes while nothing rests; a moving tool never
// touches a resting sphere; waking creates no energy; restart and thread count change nothing.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>

#include "furrow/common/error.hpp"
#include "furrow/h5/h5.hpp"
#include "helpers.hpp"

namespace furrow::simlink::test {
namespace {

constexpr double kBox = 0.1;  // m, square box, open top

// Spheres of radii 4-6 mm on a jittered lattice in a closed-floor box, poured under gravity with
// local damping and then left without it: a small bed at rest, the same every time.
World poured_bed(int columns, int layers, std::int64_t settle_steps) {
  World w = one_material_world(contact(1e5, 8e4, 0.5, 0.3, 0.3));
  w.set_gravity({0, 0, -9.81});
  w.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  w.add_wall(plane("x0", {0, 0, 0}, {1, 0, 0}));
  w.add_wall(plane("x1", {kBox, 0, 0}, {-1, 0, 0}));
  w.add_wall(plane("y0", {0, 0, 0}, {0, 1, 0}));
  w.add_wall(plane("y1", {0, kBox, 0}, {0, -1, 0}));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(0.004, 0.006), jitter(-0.0005, 0.0005);
  const double pitch = kBox / columns;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < columns; ++j)
      for (int i = 0; i < columns; ++i) {
        SphereSpec s;
        s.radius = std::min(radius(rng), 0.45 * pitch);
        s.position = {(i + 0.5) * pitch + jitter(rng), (j + 0.5) * pitch + jitter(rng), 0.007 + k * 0.0125};
        w.add_sphere(s);
      }
  w.set_time_step(0.3 * w.stable_time_step());
  w.step(settle_steps / 2);  // the fall, undamped (local damping would slow it to a crawl)
  w.set_local_damping(0.7);  // then settled quasi-statically
  w.step(settle_steps / 2);
  w.set_local_damping(0);
  w.step(settle_steps / 8);
  return w;
}

RestingRule rule(double distance_m = 2e-5, double time_s = 0.004) {
  RestingRule r;
  r.enabled = true;
  r.distance_m = distance_m;
  r.time_s = time_s;
  return r;
}

double total_energy(const World& w) { return kinetic_energy(w) + potential_energy(w) + elastic_energy(w); }

std::int64_t top_sphere(const World& w) {
  const auto& p = w.particles();
  std::size_t best = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p.z[i] > p.z[best]) best = i;
  return p.id[best];
}

TEST(RestingRegions, ASettledBedComesToRestAndStaysPut) {
  World w = poured_bed(7, 8, 40000);
  const std::size_t n = w.num_particles();
  w.set_resting(rule());
  w.step(std::int64_t(0.01 / w.time_step()));
  // The bed was at rest (local damping, then a quarter of the time without): nearly all of it
  // stays within 20 um of one place for 4 ms. A few spheres may still creep; 90 % is the claim.
  EXPECT_GT(w.resting().count(), 9 * n / 10) << w.resting().count() << " of " << n;
  std::vector<Vec3> before;
  for (std::size_t id = 0; id < n; ++id) before.push_back(w.sphere(std::int64_t(id)).position);
  w.step(500);
  std::size_t still = 0;
  for (std::size_t id = 0; id < n; ++id) {
    if (!w.resting().at(w.index_of(std::int64_t(id)))) continue;
    ++still;
    // Frozen exactly: a resting sphere is not integrated at all.
    EXPECT_EQ(w.sphere(std::int64_t(id)).position.z, before[id].z);
    EXPECT_EQ(norm(w.sphere(std::int64_t(id)).velocity), 0.0);
  }
  EXPECT_GT(still, 9 * n / 10);
}

TEST(RestingRegions, NothingChangesWhileNothingRests) {
  // Two copies of one bed, one with the rule on but a rest time longer than the run: every
  // step must be bit for bit the plain step (the rule's bookkeeping touches no physics).
  World a = poured_bed(5, 4, 4000);
  World b = a;
  a.set_velocity(top_sphere(a), {0.3, 0, -0.5});  // something moving, so the run is not trivial
  b.set_velocity(top_sphere(b), {0.3, 0, -0.5});
  b.set_resting(rule(2e-5, 1.0));
  a.step(1500);
  b.step(1500);
  ASSERT_EQ(b.resting().count(), 0u);
  for (std::size_t id = 0; id < a.num_particles(); ++id) {
    const auto i = std::int64_t(id);
    EXPECT_EQ(a.sphere(i).position.x, b.sphere(i).position.x);
    EXPECT_EQ(a.sphere(i).position.z, b.sphere(i).position.z);
    EXPECT_EQ(a.sphere(i).velocity.z, b.sphere(i).velocity.z);
  }
}

TEST(RestingRegions, AMovingToolNeverTouchesARestingSphere) {
  World w = poured_bed(7, 8, 40000);
  // A square plate (two triangles) held 2 mm over part of the bed; adding it prepares the world
  // anew (contact histories rebuilt), so the bed rests again before the rule is switched on.
  const auto& p = w.particles();
  const double lo = 0.02, hi = 0.06;
  double top = 0;  // of the spheres under the plate
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > lo && p.x[i] < hi && p.y[i] > lo && p.y[i] < hi) top = std::max(top, p.z[i] + p.radius[i]);
  const double z0 = top + 0.002;
  TriangleMesh plate;
  plate.name = "plate";
  plate.triangles = {{{lo, lo, z0}, {hi, lo, z0}, {hi, hi, z0}}, {{lo, lo, z0}, {hi, hi, z0}, {lo, hi, z0}}};
  plate.reference_point = {0.5 * (lo + hi), 0.5 * (lo + hi), z0};
  const int m = w.add_mesh(plate);
  w.set_local_damping(0.7);
  w.step(8000);
  w.set_local_damping(0);
  w.step(2000);
  w.set_resting(rule());
  w.step(std::int64_t(0.01 / w.time_step()));
  const std::size_t resting_before = w.resting().count();
  ASSERT_GT(resting_before, w.num_particles() / 2);
  w.set_mesh_velocity(m, {0, 0, -0.2});  // pressed down into the bed
  std::size_t touched = 0, checks = 0;
  const std::int64_t steps = std::int64_t(0.008 / 0.2 / w.time_step());  // 8 mm of travel
  for (std::int64_t s = 0; s < steps; ++s) {
    w.step(1);
    const double zp = z0 + w.boundaries().mesh_offset(m).z;
    const auto& q = w.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      const bool under = q.x[i] > lo && q.x[i] < hi && q.y[i] > lo && q.y[i] < hi;
      if (!under || zp - q.z[i] >= q.radius[i]) continue;
      ++checks;
      // It touches the plate: it must be awake (woken while the plate was a skin away).
      EXPECT_FALSE(w.resting().at(w.index_of(q.id[i]))) << "sphere " << q.id[i] << " rests under the plate at step " << s;
    }
    touched = std::max(touched, std::size_t(w.contacts().boundaries));
  }
  EXPECT_GT(checks, 0u);
  EXPECT_GT(touched, 0u);
  EXPECT_GT(w.boundaries().mesh_load(m).force.z, 0.0);  // the soil pushes the plate back up
  EXPECT_GT(w.resting().wake_events(), 0u);
  // (8 mm into a 10 cm box moves every sphere of it by more than 20 um, so the whole bed ends
  // awake here; in a soil bin the soil far from the tool stays at rest: docs/dem-model.md.)
}

TEST(RestingRegions, WakingCreatesNoEnergy) {
  // A sphere kicked into a resting bed wakes it where it hits. Total energy (kinetic, potential,
  // springs) may only fall: dashpots and friction dissipate, and a woken sphere starts from
  // rest with the forces the frozen packing held. Tolerance: 2 % of the kick's energy, the
  // size of velocity Verlet's fluctuation in a collision at this step (the same run without
  // resting shows it: its largest rise is checked against the same bound).
  for (const bool resting : {true, false}) {
    World w = poured_bed(7, 8, 40000);
    if (resting) {
      w.set_resting(rule());
      w.step(std::int64_t(0.01 / w.time_step()));
      ASSERT_GT(w.resting().count(), w.num_particles() / 2);
    }
    const std::int64_t id = top_sphere(w);
    const Vec3 v{0.2, 0.1, -1.5};
    w.set_velocity(id, v);
    w.step(1);
    const double kick = 0.5 * w.sphere(id).mass * norm2(v);
    const double e0 = total_energy(w);
    double rise = 0;
    for (int s = 0; s < 100; ++s) {
      w.step(20);
      rise = std::max(rise, total_energy(w) - e0);
    }
    EXPECT_LT(rise, 0.02 * kick) << (resting ? "resting on" : "resting off") << ": rise " << rise << " J, kick " << kick << " J";
    if (resting) {
      EXPECT_GT(w.resting().wake_events(), 0u);
    }
  }
}

TEST(RestingRegions, ARestartContinuesBitIdentically) {
  World w = poured_bed(6, 6, 30000);
  w.set_resting(rule());
  w.step(std::int64_t(0.006 / w.time_step()));
  w.set_velocity(top_sphere(w), {0, 0, -1.0});
  w.step(100);
  ASSERT_GT(w.resting().count(), 0u);
  const auto path = temp_path("resting_restart.h5");
  {
    h5::File f(path, h5::File::Mode::create_truncate);
    w.save_checkpoint(f.root().create_group("checkpoint"));
  }
  World again = poured_bed(6, 6, 0);  // the same set-up; its state is replaced by the checkpoint
  again.set_resting(rule());            // first: switching the rule on starts every count afresh
  {
    h5::File f(path, h5::File::Mode::read_only);
    again.load_checkpoint(f.root().open_group("checkpoint"));
  }
  EXPECT_EQ(again.resting().count(), w.resting().count());
  w.step(800);
  again.step(800);
  EXPECT_EQ(again.resting().count(), w.resting().count());
  for (std::size_t id = 0; id < w.num_particles(); ++id) {
    const auto i = std::int64_t(id);
    EXPECT_EQ(again.sphere(i).position.x, w.sphere(i).position.x);
    EXPECT_EQ(again.sphere(i).position.z, w.sphere(i).position.z);
    EXPECT_EQ(again.resting().at(again.index_of(i)), w.resting().at(w.index_of(i)));
  }
}

TEST(RestingRegions, TheThreadCountChangesNothing) {
  // Over 2048 spheres, so the parallel loops (and the wake marks from two threads) are used.
  const int saved = omp_get_max_threads();
  std::vector<Vec3> end[2];
  std::size_t resting[2] = {0, 0}, resting_end[2] = {0, 0}, wakes[2] = {0, 0};
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    World w = poured_bed(14, 11, 6000);
    ASSERT_GE(w.num_particles(), 2048u);
    w.set_resting(rule(2e-5, 0.002));
    w.step(std::int64_t(0.004 / w.time_step()));
    resting[t] = w.resting().count();
    w.set_velocity(top_sphere(w), {0.5, 0, -1.0});
    w.step(600);
    resting_end[t] = w.resting().count();
    wakes[t] = w.resting().wake_events();
    for (std::size_t id = 0; id < w.num_particles(); ++id) end[t].push_back(w.sphere(std::int64_t(id)).position);
  }
  omp_set_num_threads(saved);
  EXPECT_GT(resting[0], 0u);
  EXPECT_GT(wakes[0], 0u);
  EXPECT_EQ(resting[0], resting[1]);
  EXPECT_EQ(resting_end[0], resting_end[1]);
  EXPECT_EQ(wakes[0], wakes[1]);
  for (std::size_t k = 0; k < end[0].size(); ++k) {
    EXPECT_EQ(end[0][k].x, end[1][k].x);
    EXPECT_EQ(end[0][k].z, end[1][k].z);
  }
}

TEST(RestingRegions, BadRulesAreRefused) {
  World w = one_material_world(contact(1e5, 8e4, 0.5, 0.3, 0.3));
  RestingRule r = rule();
  r.distance_m = 0;
  EXPECT_THROW(w.set_resting(r), Error);
  r = rule();
  r.time_s = -1;
  EXPECT_THROW(w.set_resting(r), Error);
}

}  // namespace
}  // namespace furrow::simlink::test
