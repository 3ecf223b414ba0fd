// Closed-form checks of the linear contact: head-on impact, drop on a plane and on a mesh of the
// same plane, oblique impact in gross sliding, energy and momentum conservation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "furrow/dem/scene.hpp"
#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

namespace {

// Linear spring-dashpot with no tension (the force is clamped at zero): solution for the
// overlap delta(t) = v0/wd e^{-beta w0 t} sin(wd t) until k delta + c delta' = 0, i.e. until
// tan(wd t) = -2 beta sqrt(1-beta^2) / (1 - 2 beta^2). Returns that time and the rebound speed
// ratio (the coefficient of restitution).
struct Impact {
  double force_duration, restitution;
};
Impact clamped_spring_dashpot(double k, double m_eff, double beta) {
  const double w0 = std::sqrt(k / m_eff), wd = w0 * std::sqrt(1 - beta * beta);
  const double t = (kPi - std::atan2(2 * beta * std::sqrt(1 - beta * beta), 1 - 2 * beta * beta)) / wd;
  const double rate = std::exp(-beta * w0 * t) * (std::cos(wd * t) - beta * w0 / wd * std::sin(wd * t));
  return {t, -rate};
}

}  // namespace

TEST(LinearContact, HeadOnImpactDurationAndRestitution) {
  const double R = 0.01, kn = 1e5, beta = 0.3, v0 = 1.0;
  World w = one_material_world(contact(kn, 0, 0, beta, 0));
  w.add_sphere({{-R, 0, 0}, {0.5 * v0, 0, 0}, {}, R, 0, false});
  w.add_sphere({{R, 0, 0}, {-0.5 * v0, 0, 0}, {}, R, 0, false});
  const double m = sphere_mass(2500, R), m_eff = 0.5 * m;
  const Impact expect = clamped_spring_dashpot(kn, m_eff, beta);
  const double dt = expect.force_duration / 2000;
  w.set_time_step(dt);
  int steps_in_contact = 0;
  for (int s = 0; s < 6000; ++s) {
    w.step();
    if (w.contacts().spheres > 0) ++steps_in_contact;
  }
  const double e = (w.sphere(1).velocity.x - w.sphere(0).velocity.x) / v0;
  // Tolerance 0.5 %: the duration is counted in whole steps (1/2000 of it) and velocity Verlet
  // with the damping force from half-step velocities is first-order accurate in dt.
  EXPECT_NEAR(steps_in_contact * dt, expect.force_duration, 0.005 * expect.force_duration);
  EXPECT_NEAR(e, expect.restitution, 0.005 * expect.restitution);
  // Internal forces only: momentum stays zero to rounding.
  EXPECT_NEAR(momentum(w).x, 0.0, 1e-15 * m * v0);
}

// The dashpots are kept per neighbour entry (computed when the list is built): a contact model
// set after the lists exist must reach them. An impact with the damping set from the start and
// one whose damping is set after the first (contact-free) evaluation end the same, bit for bit;
// had the entries kept the undamped coefficients, the rebound would be elastic.
TEST(LinearContact, ContactModelSetAfterTheListsReachesTheirDashpots) {
  const double R = 0.01, kn = 1e5, v0 = 1.0, dt = 1e-6;
  auto run = [&](bool late) {
    World w = one_material_world(contact(kn, 0, 0, late ? 0.0 : 0.3, 0));
    w.add_sphere({{-R, 0, 0}, {0.5 * v0, 0, 0}, {}, R, 0, false});
    w.add_sphere({{R, 0, 0}, {-0.5 * v0, 0, 0}, {}, R, 0, false});
    w.set_time_step(dt);
    w.step(0);  // builds the lists
    if (late) w.set_contact(0, 0, contact(kn, 0, 0, 0.3, 0));
    w.step(3000);
    return w.sphere(1).velocity.x - w.sphere(0).velocity.x;
  };
  const double early = run(false), late = run(true);
  EXPECT_EQ(early, late);
  EXPECT_LT(early, 0.9 * v0);  // damped: well below the elastic rebound
}

namespace {

// A sphere dropped on the floor z = 0, given either as a plane wall or as a triangle mesh of the
// same plane (the impact point is made to fall on a shared vertex of six triangles).
struct DropResult {
  std::vector<double> z, fz;
};
DropResult drop(bool mesh, Vec3 start, Vec3 v0, double mu) {
  const double R = 0.01;
  World w = one_material_world(contact(1e5, 8e4, mu, 0.2, 0.2));
  w.set_gravity({0, 0, -9.81});
  w.add_sphere({start, v0, {}, R, 0, false});
  if (mesh) {
    TriangleMesh tm;
    tm.name = "floor";
    // A fan of triangles around the origin plus a regular grid, so the sphere meets faces,
    // edges and vertices.
    const double h = 0.02;
    for (int i = -5; i < 5; ++i)
      for (int j = -5; j < 5; ++j) {
        const Vec3 a{i * h, j * h, 0}, b{(i + 1) * h, j * h, 0}, c{(i + 1) * h, (j + 1) * h, 0}, d{i * h, (j + 1) * h, 0};
        tm.triangles.push_back({a, b, c});
        tm.triangles.push_back({a, c, d});
      }
    w.add_mesh(tm);
  } else {
    w.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  }
  w.set_time_step(2e-6);
  DropResult r;
  for (int s = 0; s < 40000; ++s) {
    w.step();
    r.z.push_back(w.sphere(0).position.z);
    r.fz.push_back(mesh ? w.boundaries().mesh_load(0).force.z : w.boundaries().wall_load(0).force.z);
  }
  return r;
}

}  // namespace

TEST(LinearContact, DropOnPlaneAndOnMeshReboundTheSame) {
  // Straight down onto a vertex shared by six triangles (x = y = 0), from 2 cm above.
  const auto p = drop(false, {0, 0, 0.03}, {0, 0, -1}, 0.5);
  const auto m = drop(true, {0, 0, 0.03}, {0, 0, -1}, 0.5);
  double zmax_after = 0;
  for (std::size_t k = 0; k < p.z.size(); ++k) {
    // Tolerance 1e-9 relative: the mesh and the plane compute the same contact point through
    // different arithmetic (barycentric projection vs plane projection).
    ASSERT_NEAR(p.z[k], m.z[k], 1e-9) << "step " << k;
    ASSERT_NEAR(p.fz[k], m.fz[k], 1e-6 * (1 + std::abs(p.fz[k]))) << "step " << k;
    zmax_after = std::max(zmax_after, p.z[k]);
  }
  // It did bounce (sanity check of the scenario, not a precision check): the floor was pushed
  // down hard, and the sphere came back up.
  EXPECT_LT(*std::min_element(p.fz.begin(), p.fz.end()), -10.0);
  EXPECT_GT(zmax_after, 0.012);
}

TEST(LinearContact, SlidingAcrossMeshEdgesFeelsThePlaneForce) {
  // Sliding and rolling obliquely across edges and vertices of the mesh: the contact force must
  // match the plane wall's at every step (no double counting at shared edges, shear history
  // carried from one triangle to the next).
  const Vec3 start{-0.07, -0.05, 0.0099}, v{1.0, 0.7, 0};
  const auto p = drop(false, start, v, 0.3);
  const auto m = drop(true, start, v, 0.3);
  for (std::size_t k = 0; k < p.z.size(); ++k) {
    // Same reason as above: equal physics, different rounding.
    ASSERT_NEAR(p.fz[k], m.fz[k], 1e-6 * (1 + std::abs(p.fz[k]))) << "step " << k;
  }
}

TEST(LinearContact, DropOnPlaneRestitutionMatchesClosedForm) {
  const double R = 0.01, kn = 1e5, beta = 0.4, v0 = 2.0;
  World w = one_material_world(contact(kn, 0, 0, beta, 0));
  w.add_sphere({{0, 0, R}, {0, 0, -v0}, {}, R, 0, false});
  w.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  const Impact expect = clamped_spring_dashpot(kn, sphere_mass(2500, R), beta);
  w.set_time_step(expect.force_duration / 2000);
  w.step(5000);
  // Tolerance 0.5 %: first-order damping error of the integrator at 2000 steps per contact.
  EXPECT_NEAR(w.sphere(0).velocity.z / v0, expect.restitution, 0.005 * expect.restitution);
}

TEST(LinearContact, ObliqueImpactGrossSlidingCoulombImpulse) {
  // Gross sliding through the whole contact: the tangential impulse is mu times the normal one,
  // so dv_t = -mu (1 + e) v_n0 and dw = R mu m (1 + e) v_n0 / I. No damping: e = 1.
  const double R = 0.01, mu = 0.1, vn = 1.0, vt = 1.0;
  World w = one_material_world(contact(1e5, 1e5, mu, 0, 0));
  w.add_sphere({{0, 0, R}, {vt, 0, -vn}, {}, R, 0, false});
  w.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}));
  const double m = sphere_mass(2500, R), I = 0.4 * m * R * R;
  w.set_time_step(kPi * std::sqrt(m / 1e5) / 2000);
  w.step(5000);
  const double e = w.sphere(0).velocity.z / vn;
  // Tolerance 0.2 %: step discretisation at 2000 steps per contact.
  EXPECT_NEAR(e, 1.0, 2e-3);
  const double jn = m * (1 + e) * vn;
  EXPECT_NEAR(w.sphere(0).velocity.x - vt, -mu * jn / m, 2e-3 * mu * jn / m);
  // The friction force acts at the contact point on the wall, R - delta from the centre, so the
  // angular impulse is mu (R Jn - integral of delta Fn dt); for the undamped spring
  // delta = delta_m sin(w0 t) that integral is kn delta_m^2 pi / (2 w0), delta_m = vn / w0.
  const double w0 = std::sqrt(1e5 / m), dm = vn / w0;
  const double dw = mu * (R * jn - 1e5 * dm * dm * kPi / (2 * w0)) / I;
  EXPECT_NEAR(w.sphere(0).angular_velocity.y, dw, 2e-3 * dw);
  // Still sliding at the end: the contact point slips forward.
  EXPECT_GT(w.sphere(0).velocity.x - w.sphere(0).angular_velocity.y * R, 0.0);
}

namespace {
World gas_in_box(double mu, double beta, unsigned seed, int per_side) {
  World w = one_material_world(contact(1e5, 8e4, mu, beta, beta));
  add_soil_bin(w, "box", {0, 0, 0}, {0.2, 0.2, 0.2}, 0, false);
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const double pitch = 0.2 / per_side;
  for (int i = 0; i < per_side; ++i)
    for (int j = 0; j < per_side; ++j)
      for (int k = 0; k < per_side; ++k) {
        const double r = 0.008 + 0.004 * (0.5 + 0.5 * u(g));
        w.add_sphere({{pitch * (i + 0.5), pitch * (j + 0.5), pitch * (k + 0.5)}, {u(g), u(g), u(g)}, {u(g), u(g), u(g)}, r, 0, false});
      }
  w.set_time_step(1e-5);
  return w;
}
}  // namespace

TEST(LinearContact, EnergyConservedWithoutDampingOrFriction) {
  World w = gas_in_box(0.0, 0.0, 7, 5);
  w.step(0);
  const double e0 = kinetic_energy(w) + elastic_energy(w);
  double worst = 0;
  for (int s = 0; s < 100; ++s) {
    w.step(200);
    const double e = kinetic_energy(w) + elastic_energy(w);
    worst = std::max(worst, std::abs(e - e0) / e0);
  }
  EXPECT_GT(w.neighbours().builds(), 1u);
  // Bound 2e-4: velocity Verlet keeps the energy of a linear spring within O((w dt)^2), here
  // w dt ~ 0.07 at the stiffest contact, and each contact's onset between steps adds an error of
  // order k (v dt)^2; over ~20000 steps with hundreds of collisions this stays below 2e-4.
  EXPECT_LT(worst, 2e-4);
}

TEST(LinearContact, MomentumChangeEqualsWallImpulse) {
  // With damping and friction on, in a closed box with no gravity: dP/dt = minus the force on
  // the walls. Velocity Verlet gives P(n+1) - P(n) = dt/2 (F(n) + F(n+1)) exactly.
  World w = gas_in_box(0.5, 0.3, 11, 4);
  w.step(0);
  auto wall_force = [&] {
    Vec3 f;
    for (std::size_t k = 0; k < w.boundaries().num_walls(); ++k) f += w.boundaries().wall_load(int(k)).force;
    return f;
  };
  const Vec3 p0 = momentum(w);
  Vec3 impulse, f_prev = wall_force();
  double scale = 0;
  for (int s = 0; s < 20000; ++s) {
    w.step();
    const Vec3 f = wall_force();
    impulse -= 0.5 * w.time_step() * (f_prev + f);
    f_prev = f;
    scale = std::max(scale, norm(momentum(w)));
  }
  EXPECT_GT(norm(impulse), 0.1 * scale);  // walls were hit
  const Vec3 dp = momentum(w) - p0;
  // Tolerance 1e-10 of the momentum scale: only rounding of the sums over ~20000 steps.
  EXPECT_NEAR(dp.x, impulse.x, 1e-10 * scale);
  EXPECT_NEAR(dp.y, impulse.y, 1e-10 * scale);
  EXPECT_NEAR(dp.z, impulse.z, 1e-10 * scale);
}
