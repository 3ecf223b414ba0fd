// Closed-form checks of the cohesive contact law's two parts (cohesive_contact.hpp): the bridge's
// pull (its size, the energy that binds a sphere to a flat, capture and escape, re-forming on
// a new contact) and the rolling resistance (the spring and its limit); and that a contact
// without them is the linear law's to the bit.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

namespace {

CohesiveContact cohesive(double kn, double sigma, double lambda, double mu_r) {
  CohesiveContact c = contact(kn, 0, 0, 0, 0);
  c.cohesion_pa = sigma;
  c.cohesion_radius_multiplier = lambda;
  c.rolling_friction = mu_r;
  return c;
}

// A sphere against a flat: the pull is sigma pi (f^2 + 2 r d - d^2) exactly (the contact circle of
// a sphere cut by a plane), so the equilibrium overlap solves k d = sigma pi (f^2 + 2 r d - d^2)
// and the energy that binds it there is W = int_0^d0 (F_c - k d) dd.
struct Binding {
  double overlap, energy;
};
Binding flat_binding(double kn, double sigma, double foot, double r) {
  const double a = sigma * kPi, b = kn - 2 * sigma * kPi * r, c = -sigma * kPi * foot * foot;
  const double d0 = (-b + std::sqrt(b * b - 4 * a * c)) / (2 * a);
  const double w = sigma * kPi * (foot * foot * d0 + r * d0 * d0 - d0 * d0 * d0 / 3) - 0.5 * kn * d0 * d0;
  return {d0, w};
}

// One sphere (radius r) above the floor z = 0, no gravity.
World sphere_on_floor(const CohesiveContact& c, double r, double z, Vec3 v, Vec3 w, bool fixed) {
  World world = one_material_world(c);
  world.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  world.add_sphere({{0, 0, z}, v, w, r, 0, fixed});
  return world;
}

}  // namespace

TEST(ContactCohesion, PullOffIsTheBridgeFootAndGrowsWithTheContactArea) {
  const double r1 = 0.01, r2 = 0.006, sigma = 5e4, lambda = 0.8;
  const CohesiveContact c = cohesive(4e5, sigma, lambda, 0);
  const double foot = lambda * std::min(r1, r2);
  // At touch (overlap -> 0) the pull is the foot's area times the stress: what it takes to part
  // two touching spheres quasi-statically.
  EXPECT_NEAR(cohesion_force(c, 0, r1, r2), sigma * kPi * foot * foot, 1e-12 * sigma * kPi * foot * foot);
  // Pressed in, the contact circle adds: a^2 from the geometry of two cut spheres, which is
  // 2 R* d to first order in the overlap d.
  const double d = 1e-5, r_eff = r1 * r2 / (r1 + r2);
  const double extra = cohesion_force(c, d, r1, r2) - cohesion_force(c, 0, r1, r2);
  EXPECT_NEAR(extra, sigma * kPi * 2 * r_eff * d, 1e-3 * sigma * kPi * 2 * r_eff * d);
  // The law's normal force: at a vanishing overlap the pair pulls with the whole foot's force.
  CohesiveHistory h;
  const ContactForce f = CohesiveContactLaw::force(c, {{1, 0, 0}, 1e-15, {}, {}, r1, r2}, {}, 1e-6, h);
  EXPECT_NEAR(f.normal_force, -sigma * kPi * foot * foot, 1e-6 * sigma * kPi * foot * foot);
  EXPECT_GT(f.force.x, 0);  // on body i, towards j: a pull
}

TEST(ContactCohesion, ASphereAtRestOnAFlatSitsAtTheClosedFormOverlapAndEscapesOnlyAboveTheBindingSpeed) {
  const double r = 0.01, kn = 4e5, sigma = 1e5, lambda = 1.0;
  const CohesiveContact c = cohesive(kn, sigma, lambda, 0);
  const Binding b = flat_binding(kn, sigma, lambda * r, r);
  const double m = sphere_mass(2500, r), v_escape = std::sqrt(2 * b.energy / m);
  ASSERT_GT(b.energy, 0);
  // At rest at the equilibrium overlap it stays there: the pull and the spring balance.
  {
    World w = sphere_on_floor(c, r, r - b.overlap, {}, {}, false);
    w.set_time_step(0.02 * std::sqrt(m / kn));
    w.step(2000);
    // Tolerance: 1e-6 of the overlap; the balance is exact, only rounding moves it.
    EXPECT_NEAR(w.sphere(0).position.z, r - b.overlap, 1e-6 * b.overlap);
  }
  // Launched away from it: bound below the escape speed (it turns back into the flat), free
  // above it. 2 % either side: velocity Verlet at 1/50 of the contact's period conserves the
  // energy to well under 0.1 % over one excursion.
  auto after = [&](double v) {
    World w = sphere_on_floor(c, r, r - b.overlap, {0, 0, v}, {}, false);
    const double dt = 0.02 * std::sqrt(m / kn);
    w.set_time_step(dt);
    w.step(std::int64_t(20 * b.overlap / (0.02 * v) / dt) + 5000);
    return w.sphere(0);
  };
  const SphereState bound = after(0.98 * v_escape), freed = after(1.02 * v_escape);
  EXPECT_LT(bound.position.z, r + 1e-3 * r);
  EXPECT_GT(freed.position.z, r);
  EXPECT_GT(freed.velocity.z, 0);
  // The freed sphere keeps the kinetic energy it had beyond the binding energy.
  EXPECT_NEAR(0.5 * m * freed.velocity.z * freed.velocity.z, 0.5 * m * std::pow(1.02 * v_escape, 2) - b.energy,
              0.01 * b.energy);
}

TEST(ContactCohesion, WithoutDampingTheBridgeGivesBackWhatItTookEnergyIsNotCreated) {
  // A sphere that comes in at speed v leaves at v: the pull gives kinetic energy on the way in
  // and takes it back on the way out (a potential, zero at touch). With friction, rolling
  // resistance and a spin, the total (kinetic, rotational, the springs, the bridge) never rises.
  const double r = 0.01, kn = 4e5, sigma = 1e5;
  const CohesiveContact c = cohesive(kn, sigma, 1.0, 0);
  const double m = sphere_mass(2500, r);
  const Binding b = flat_binding(kn, sigma, r, r);
  const double v = 2 * std::sqrt(2 * b.energy / m);
  World w = sphere_on_floor(c, r, r + 1e-4, {0, 0, -v}, {}, false);
  const double dt = 0.01 * std::sqrt(m / kn);
  w.set_time_step(dt);
  w.step(std::int64_t(4e-4 / v / dt) + 4000);
  ASSERT_GT(w.sphere(0).velocity.z, 0);
  // 0.5 %: the force jumps by the foot's pull at touch, which velocity Verlet resolves to O(dt).
  EXPECT_NEAR(w.sphere(0).velocity.z, v, 0.005 * v);

  CohesiveContact rough = cohesive(kn, sigma, 1.0, 0.3);
  rough.contact_shear_stiffness_n_per_m = 3.5e5;
  rough.friction = 0.5;
  rough.damping_ratio_normal = 0.3;
  World s = sphere_on_floor(rough, r, r - b.overlap, {0.2, 0, 0}, {0, 40, 0}, false);
  s.set_time_step(dt);
  const double inertia = 0.4 * m * r * r;
  auto total = [&](const World& x) {
    const SphereState q = x.sphere(0);
    const double delta = std::max(0.0, r - q.position.z);
    return 0.5 * m * norm2(q.velocity) + 0.5 * inertia * norm2(q.angular_velocity) + elastic_energy(x) +
           CohesiveContactLaw::cohesion_energy(rough, delta, r, 0);
  };
  s.step(1);  // the lists are made by the first step; the energy reads the contacts from them
  const double e0 = total(s);
  const SphereState q0 = s.sphere(0);
  const double kinetic0 = 0.5 * m * norm2(q0.velocity) + 0.5 * inertia * norm2(q0.angular_velocity);
  // The scale the integration's error is measured against: the energies in play.
  const double scale = kinetic0 + elastic_energy(s) - CohesiveContactLaw::cohesion_energy(rough, r - q0.position.z, r, 0);
  double highest = e0;
  for (int k = 0; k < 200; ++k) {
    s.step(50);
    highest = std::max(highest, total(s));
  }
  // The rolling spring's energy is not in elastic_energy; it only adds, so leaving it out can
  // only lower the total. 1e-3 of the energies in play for the integration's own error. (The
  // total is negative: the sphere is bound to the flat.)
  EXPECT_LE(highest, e0 + 1e-3 * scale);
  EXPECT_LT(total(s), e0 - 0.3 * kinetic0);  // friction and the dashpot took their share
}

TEST(ContactCohesion, ANewContactIsCohesiveToo) {
  // Two spheres that never touched are sent together slowly, with a normal dashpot: they do not
  // rebound but stay stuck (the bridge forms on the new contact), at the closed-form overlap of
  // the pair, k d = F_c(d).
  const double r = 0.008, kn = 4e5, sigma = 5e4;
  CohesiveContact c = cohesive(kn, sigma, 1.0, 0);
  c.damping_ratio_normal = 0.5;
  World w = one_material_world(c);
  w.add_sphere({{-r - 2e-4, 0, 0}, {0.01, 0, 0}, {}, r, 0, false});
  w.add_sphere({{r + 2e-4, 0, 0}, {-0.01, 0, 0}, {}, r, 0, false});
  const double m = sphere_mass(2500, r);
  w.set_time_step(0.02 * std::sqrt(0.5 * m / kn));
  w.step(200000);
  const double gap = w.sphere(1).position.x - w.sphere(0).position.x - 2 * r;
  ASSERT_LT(gap, 0) << "the pair rebounded: no cohesion on the new contact";
  // Equilibrium: k d = sigma pi (f^2 + a^2(d)); Newton on the closed form.
  double d = -gap;
  for (int k = 0; k < 20; ++k) {
    const double g = kn * d - cohesion_force(c, d, r, r);
    const double dg = kn - (cohesion_force(c, d * (1 + 1e-6), r, r) - cohesion_force(c, d, r, r)) / (1e-6 * d);
    d -= g / dg;
  }
  EXPECT_NEAR(-gap, d, 1e-4 * d);  // at rest to 1e-4 of the overlap after 4000 contact periods
  EXPECT_NEAR(w.sphere(0).velocity.x, 0, 1e-6);
}

TEST(RollingResistance, TheMomentGrowsAsItsSpringAndStopsAtItsLimit) {
  // A kinematic sphere spun about x while pressed into the floor by d: the floor's rolling
  // spring gives M = -k_r w t (k_r = 2.25 kn mu_r^2 R^2, R* = R against a flat) until
  // |M| = mu_r R kn d, then stays there (plastic). No shear spring or friction, so the moment is
  // the rolling part alone.
  const double r = 0.01, kn = 4e5, mu_r = 0.3, d = 2e-5, omega = 0.5, dt = 1e-6;
  const CohesiveContact c = cohesive(kn, 0, 1.0, mu_r);
  World w = sphere_on_floor(c, r, r - d, {}, {omega, 0, 0}, true);
  w.set_time_step(dt);
  const double kr = 2.25 * kn * mu_r * mu_r * r * r, limit = mu_r * r * kn * d;
  const std::int64_t elastic_steps = std::int64_t(0.5 * limit / (kr * omega * dt));
  w.step(elastic_steps);
  // Exact to rounding: the spring's increments sum linearly while under the limit.
  EXPECT_NEAR(w.sphere(0).torque.x, -kr * omega * dt * double(elastic_steps), 1e-9 * limit);
  EXPECT_NEAR(w.sphere(0).torque.y, 0, 1e-12 * limit);
  w.step(4 * elastic_steps);
  EXPECT_NEAR(w.sphere(0).torque.x, -limit, 1e-9 * limit);
  // The floor feels the opposite moment (about its reference point the force adds a lever; here
  // the normal force acts along z through the point below the centre, so only M remains in x).
  EXPECT_NEAR(w.boundaries().wall_load(0).moment.x, limit, 1e-6 * limit);
}

TEST(RollingResistance, TwoSpheresGetOppositeMomentsAndSpinningTogetherIsFree) {
  const double r = 0.01, kn = 4e5, mu_r = 0.2, dt = 1e-6;
  const CohesiveContact c = cohesive(kn, 0, 1.0, mu_r);
  auto moments = [&](Vec3 w0, Vec3 w1) {
    World w = one_material_world(c);
    w.add_sphere({{0, 0, 0}, {}, w0, r, 0, true});
    w.add_sphere({{2 * r - 1e-5, 0, 0}, {}, w1, r, 0, true});
    w.set_time_step(dt);
    w.step(100);
    return std::make_pair(w.sphere(0).torque, w.sphere(1).torque);
  };
  const auto [a0, a1] = moments({0, 0.4, 0}, {0, -0.4, 0});  // rolling on each other
  EXPECT_LT(a0.y, 0);
  EXPECT_DOUBLE_EQ(a0.y, -a1.y);
  const auto [b0, b1] = moments({0, 0.4, 0}, {0, 0.4, 0});  // the pair turning as one: no rolling
  EXPECT_EQ(b0.y, 0.0);
  EXPECT_EQ(b1.y, 0.0);
  const auto [t0, t1] = moments({0.4, 0, 0}, {0, 0, 0});  // twist about the normal: free
  EXPECT_EQ(t0.x, 0.0);
}

TEST(CohesiveContact, WithoutItsPartsItIsTheLinearLawToTheBit) {
  const LinearContact lin = contact(4e5, 3.5e5, 0.5, 0.3, 0.2);
  const CohesiveContact coh(lin);
  Vec3 sh_lin{1e-3, 2e-3, 0}, v{0.1, -0.2, 0.05};
  CohesiveHistory h{sh_lin, {}};
  const ContactDamping damp = contact_damping(lin, 1e-3);
  for (int k = 0; k < 50; ++k) {
    const ContactForce a = LinearContactLaw::force(lin, {{0, 0, 1}, 1e-5 * (1 + k % 7), v, {}, 0.01, 0.01}, damp, 1e-6, sh_lin);
    const ContactForce b =
        CohesiveContactLaw::force(coh, {{0, 0, 1}, 1e-5 * (1 + k % 7), v, {0, 3, 0}, 0.01, 0.01}, damp, 1e-6, h);
    ASSERT_EQ(a.force.x, b.force.x);
    ASSERT_EQ(a.force.y, b.force.y);
    ASSERT_EQ(a.force.z, b.force.z);
    ASSERT_FALSE(b.has_moment);
  }
  EXPECT_EQ(sh_lin.x, h.shear.x);
  // And its JSON, so a bed's hash made from it, is the linear contact's.
  EXPECT_EQ(coh.to_json().dump(), lin.to_json().dump());
}

TEST(RollingResistance, TheStableStepCountsTheRollingSpringOnlyWhereItIsTheStiffer) {
  // The rolling spring's k_r / I is at most 5.625 mu_r^2 kn / m: at mu_r = 1 the step shrinks by
  // sqrt(5.625); at mu_r = 0.3 (0.51 kn) the normal spring still sets it.
  auto step = [](double mu_r) {
    World w = one_material_world(cohesive(4e5, 0, 1.0, mu_r));
    w.add_sphere({{0, 0, 0}, {}, {}, 0.01, 0, false});
    return w.stable_time_step();
  };
  EXPECT_NEAR(step(1.0) / step(0.0), 1 / std::sqrt(5.625), 1e-12);
  EXPECT_EQ(step(0.3), step(0.0));
}
