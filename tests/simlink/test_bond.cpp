// Parallel bond checks: axial stiffness (bond + contact in compression, bond alone in tension),
// tensile and shear strength, twisting and bending stiffness from the bond's inertia.
#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/dem/snapshots.hpp"
#include "helpers.hpp"
#include "xdmf_check.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

namespace {

constexpr double R = 0.01, kn = 1e5, knb = 1e8, ksb = 5e7;

ParallelBondModel bond_model(double sigma_c = 1e12, double tau_c = 1e12) {
  ParallelBondModel b;
  b.radius_multiplier = 0.8;
  b.normal_stiffness_pa_per_m = knb;
  b.shear_stiffness_pa_per_m = ksb;
  b.normal_strength_pa = sigma_c;
  b.shear_strength_pa = tau_c;
  return b;
}

// Two touching spheres along x, both kinematic (fixed) so that the test drives the motion
// exactly; sphere 1 moves with v1 and spins with w1, sphere 0 spins with w0.
World bonded_pair(Vec3 v1, Vec3 w0, Vec3 w1, const ParallelBondModel& b) {
  World w = one_material_world(contact(kn, 8e4, 0.5, 0, 0));
  w.set_bond_model(0, 0, b);
  w.add_sphere({{0, 0, 0}, {}, w0, R, 0, true});
  w.add_sphere({{2 * R, 0, 0}, v1, w1, R, 0, true});
  w.add_bond(0, 1);
  w.set_time_step(1e-6);
  return w;
}

double bond_area(const ParallelBondModel& b) { return kPi * std::pow(b.radius_multiplier * R, 2); }
double bond_inertia(const ParallelBondModel& b) { return 0.25 * kPi * std::pow(b.radius_multiplier * R, 4); }

}  // namespace

TEST(ParallelBond, TensionIsBondAloneCompressionIsBondPlusContact) {
  const auto b = bond_model();
  const double kb = knb * bond_area(b), v = 0.01;
  for (double sign : {+1.0, -1.0}) {
    World w = bonded_pair({sign * v, 0, 0}, {}, {}, b);
    w.step(1000);
    const double u = w.sphere(1).position.x - 2 * R;  // stretch (> 0) or overlap (< 0)
    const double fx = w.sphere(1).force.x;           // force on sphere 1
    const double k_expect = sign > 0 ? kb : kb + kn;
    // Tolerance 1e-3: the bond force is built from increments of the relative velocity at the
    // step's start (a lag of at most one step in 1000) while the contact uses the overlap itself.
    EXPECT_NEAR(-fx / u, k_expect, 1e-3 * k_expect) << (sign > 0 ? "tension" : "compression");
    EXPECT_EQ(w.bonds().counts().intact, 1u);
  }
}

TEST(ParallelBond, BreaksInTensionAtStrengthTimesArea) {
  const double sigma_c = 2e4;
  const auto b = bond_model(sigma_c, 1e12);
  const double area = bond_area(b), kb = knb * area, v = 0.01, dt = 1e-6;
  World w = bonded_pair({v, 0, 0}, {}, {}, b);
  double peak = 0;
  while (w.bonds().counts().intact == 1 && w.steps_done() < 100000) {
    w.step();
    if (w.bonds().counts().intact == 1) peak = std::max(peak, -w.sphere(1).force.x);
  }
  EXPECT_EQ(w.bonds().counts().broken_tensile, 1u);
  EXPECT_EQ(w.bonds().counts().broken_shear, 0u);
  // The largest force carried is within one step's increment (kb v dt) of sigma_c x area.
  EXPECT_LE(peak, sigma_c * area);
  EXPECT_GE(peak, sigma_c * area - 1.01 * kb * v * dt);
  // Once broken, nothing holds the pair (the spheres are apart: no contact either).
  w.step();
  EXPECT_EQ(w.sphere(1).force.x, 0.0);
}

TEST(ParallelBond, LiquidBridgeRupturesAtItsDistance) {
  // Strengths out of reach, so only the bridge can end the bond. Each sphere has this one bond,
  // so the bridge holds both spheres' water: V = 2 w m / rho_w, and S_c = V^(1/3).
  auto b = bond_model();
  b.rupture_moisture_by_mass = 0.19;
  const double v = 0.5, dt = 1e-6;
  World w = bonded_pair({v, 0, 0}, {}, {}, b);
  const double s_c = std::cbrt(2 * 0.19 * w.sphere(0).mass / 1000.0);
  double last_gap = 0;
  while (w.bonds().counts().intact == 1 && w.steps_done() < 2000000) {
    last_gap = w.sphere(1).position.x - 2 * R;
    w.step();
  }
  EXPECT_EQ(w.bonds().counts().broken_tensile, 1u);
  EXPECT_EQ(w.bonds().counts().broken_shear, 0u);
  // The gap is checked each step: the bond broke on the first step that found it beyond S_c,
  // so the gap before that step is within one step's travel (v dt) below S_c.
  EXPECT_LE(last_gap, s_c);
  EXPECT_GE(last_gap, s_c - 1.01 * v * dt);
}

TEST(ParallelBond, ModelSetAfterTheBondsExistGivesThemItsRupture) {
  // The bond starts without moisture and runs some steps (lists built, gaps derived); a model
  // with moisture set then must reach the bond already made.
  auto b = bond_model();
  const double v = 0.5, dt = 1e-6;
  World w = bonded_pair({v, 0, 0}, {}, {}, b);
  w.step(10);
  b.rupture_moisture_by_mass = 0.19;
  w.set_bond_model(0, 0, b);
  const double s_c = std::cbrt(2 * 0.19 * w.sphere(0).mass / 1000.0);
  while (w.bonds().counts().intact == 1 && w.steps_done() < 2000000) w.step();
  EXPECT_EQ(w.bonds().counts().broken_tensile, 1u);
  EXPECT_NEAR(w.sphere(1).position.x - 2 * R, s_c, 1.01 * v * dt);
}

TEST(ParallelBond, BondNumbersSurviveTheParticleSort) {
  // Bonds are stored in particle memory order, which the cell sort changes; a bond's number is
  // still the order it was added in. Pair A (added first, bond 0) sits at x = 1 m and is pulled;
  // pair B (bond 1) sits at x = 0, so the sort puts its particles, and its bond, first.
  World w = one_material_world(contact(kn, 8e4, 0.5, 0, 0));
  w.set_bond_model(0, 0, bond_model());
  w.add_sphere({{1.0, 0, 0}, {}, {}, R, 0, true});
  w.add_sphere({{1.0 + 2 * R, 0, 0}, {0.01, 0, 0}, {}, R, 0, true});
  w.add_sphere({{0, 0, 0}, {}, {}, R, 0, true});
  w.add_sphere({{2 * R, 0, 0}, {}, {}, R, 0, true});
  w.add_bond(0, 1);
  w.add_bond(2, 3);
  w.set_sort_interval(1);
  w.set_time_step(1e-6);
  w.step(100);
  ASSERT_LT(w.index_of(2), w.index_of(0));  // the sort did move pair B ahead
  EXPECT_GT(w.bonds().forces_of(0).normal_force, 0.0);  // stretched: in tension
  EXPECT_EQ(w.bonds().forces_of(1).normal_force, 0.0);
}

TEST(ParallelBond, NoRuptureWithoutMoisture) {
  // The same pull with w = 0 carries the bond to 2 R of gap without breaking it.
  const auto b = bond_model();
  World w = bonded_pair({0.5, 0, 0}, {}, {}, b);
  w.step(40000);  // 0.02 m
  EXPECT_EQ(w.bonds().counts().intact, 1u);
}

TEST(ParallelBond, BreaksInShearAtStrengthTimesArea) {
  const double tau_c = 1.5e4;
  const auto b = bond_model(1e12, tau_c);
  const double area = bond_area(b), v = 0.01;
  World w = bonded_pair({0, v, 0}, {}, {}, b);
  double peak = 0;
  while (w.bonds().counts().intact == 1 && w.steps_done() < 100000) {
    w.step();
    if (w.bonds().counts().intact == 1) peak = std::max(peak, std::abs(w.sphere(1).force.y));
  }
  EXPECT_EQ(w.bonds().counts().broken_shear, 1u);
  EXPECT_EQ(w.bonds().counts().broken_tensile, 0u);
  // Within 0.5 % of tau_c x area: one step's increment plus the small tilt of the bond axis.
  EXPECT_NEAR(peak, tau_c * area, 5e-3 * tau_c * area);
}

TEST(ParallelBond, TwistingStiffnessFromPolarInertia) {
  // Spin the spheres in opposite senses about the bond axis: the contact point does not slide,
  // so the only load is the twisting moment ks-bar J theta, theta = 2 w t.
  const auto b = bond_model();
  const double om = 0.5;
  World w = bonded_pair({}, {-om, 0, 0}, {om, 0, 0}, b);
  w.step(2000);
  const double theta = 2 * om * w.time(), J = 2 * bond_inertia(b);
  // Tolerance 1e-9: the moment is a sum of exact increments here (no geometry change).
  EXPECT_NEAR(w.sphere(1).torque.x, -ksb * J * theta, 1e-9 * ksb * J * theta);
  EXPECT_NEAR(w.sphere(0).torque.x, ksb * J * theta, 1e-9 * ksb * J * theta);
  EXPECT_NEAR(norm(w.sphere(1).force), 0.0, 1e-12);
}

TEST(ParallelBond, BendingStiffnessFromInertia) {
  // Opposite spins about y: the contact points move together (no shear), the bond bends with
  // relative rotation theta = 2 w t and carries kn-bar I theta.
  const auto b = bond_model();
  const double om = 0.5;
  World w = bonded_pair({}, {0, -om, 0}, {0, om, 0}, b);
  w.step(2000);
  const double theta = 2 * om * w.time(), I = bond_inertia(b);
  // Tolerance 1e-9: exact increments, as above.
  EXPECT_NEAR(w.sphere(1).torque.y, -knb * I * theta, 1e-9 * knb * I * theta);
  EXPECT_NEAR(w.sphere(0).torque.y, knb * I * theta, 1e-9 * knb * I * theta);
  EXPECT_NEAR(norm(w.sphere(1).force), 0.0, 1e-12);
}

TEST(ParallelBond, BendingBreaksAtRimStress) {
  // Bending alone: the rim stress is M R / I, so the bond breaks (as tensile) when
  // kn-bar I theta R / I = kn-bar R theta reaches sigma_c.
  const double sigma_c = 3e4;
  const auto b = bond_model(sigma_c, 1e12);
  const double om = 0.5, rb = b.radius_multiplier * R;
  World w = bonded_pair({}, {0, -om, 0}, {0, om, 0}, b);
  while (w.bonds().counts().intact == 1 && w.steps_done() < 1000000) w.step();
  EXPECT_EQ(w.bonds().counts().broken_tensile, 1u);
  const double theta_break = sigma_c / (knb * rb);
  // Within one step of rotation (2 w dt).
  EXPECT_NEAR(2 * om * w.time(), theta_break, 2 * om * w.time_step() * 1.01);
}

TEST(ParallelBond, BondAllWithinGap) {
  World w = one_material_world(contact(kn, 8e4, 0.5, 0, 0));
  w.set_bond_model(0, 0, bond_model());
  for (int i = 0; i < 5; ++i) w.add_sphere({{i * (2 * R + 1e-5), 0, 0}, {}, {}, R, 0, false});
  w.add_sphere({{0, 0.5, 0}, {}, {}, R, 0, false});  // far away: no bond
  EXPECT_EQ(w.bond_all_within(2e-5), 4u);
  EXPECT_EQ(w.bonds().size(), 4u);
}

namespace {

// The cemented bond: stiffness by the contact rule (kn-bar = kn / A, ks-bar = ks / A).
ParallelBondModel cemented(double sigma_c, double tau_c) {
  ParallelBondModel b;
  b.radius_multiplier = 0.8;
  b.stiffness_from_contact = true;
  b.normal_strength_pa = sigma_c;
  b.shear_strength_pa = tau_c;
  return b;
}

}  // namespace

TEST(CementedBond, AxialStiffnessIsTheContactsAndItBreaksInTensionAtStrengthTimesArea) {
  const double sigma_c = 2e4, v = 0.01, dt = 1e-6;
  const auto b = cemented(sigma_c, 1e12);
  const double area = bond_area(b);
  World w = bonded_pair({v, 0, 0}, {}, {}, b);
  w.step(1000);
  // In tension the bond alone carries the load, with the contact's kn (tolerance as in the
  // given-stiffness test: one step's lag in 1000).
  EXPECT_NEAR(-w.sphere(1).force.x / (w.sphere(1).position.x - 2 * R), kn, 1e-3 * kn);
  double peak = 0, stretch_at_peak = 0;
  while (w.bonds().counts().intact == 1 && w.steps_done() < 100000) {
    w.step();
    if (w.bonds().counts().intact == 1) peak = std::max(peak, -w.sphere(1).force.x), stretch_at_peak = w.sphere(1).position.x - 2 * R;
  }
  EXPECT_EQ(w.bonds().counts().broken_tensile, 1u);
  EXPECT_EQ(w.bonds().counts().broken_shear, 0u);
  // Breaks at sigma_c A (within one step's increment kn v dt), so at a stretch sigma_c A / kn:
  // 40 um here, where Table 1's given 1e6 Pa/m would need 20 mm.
  EXPECT_LE(peak, sigma_c * area);
  EXPECT_GE(peak, sigma_c * area - 1.01 * kn * v * dt);
  EXPECT_NEAR(stretch_at_peak, sigma_c * area / kn, 1.01 * v * dt);
}

TEST(CementedBond, ShearStiffnessIsTheContactsAndItBreaksInShearAtStrengthTimesArea) {
  const double tau_c = 1.5e4, v = 0.01, ks = 8e4;  // ks: the pair's contact (bonded_pair)
  const auto b = cemented(1e12, tau_c);
  const double area = bond_area(b);
  World w = bonded_pair({0, v, 0}, {}, {}, b);
  w.step(500);
  // Small shear: F = ks u (the bond axis has turned by u / 2R = 2.5e-4 rad: below 1e-3).
  EXPECT_NEAR(std::abs(w.sphere(1).force.y) / (w.sphere(1).position.y), ks, 1e-3 * ks);
  double peak = 0, slide_at_peak = 0;
  while (w.bonds().counts().intact == 1 && w.steps_done() < 100000) {
    w.step();
    if (w.bonds().counts().intact == 1) peak = std::max(peak, std::abs(w.sphere(1).force.y)), slide_at_peak = w.sphere(1).position.y;
  }
  EXPECT_EQ(w.bonds().counts().broken_shear, 1u);
  EXPECT_EQ(w.bonds().counts().broken_tensile, 0u);
  // Within 0.5 % of tau_c x area, as for the given stiffness (the axis's tilt), at a slide of
  // tau_c A / ks.
  EXPECT_NEAR(peak, tau_c * area, 5e-3 * tau_c * area);
  EXPECT_NEAR(slide_at_peak, tau_c * area / ks, 5e-3 * tau_c * area / ks);
}

TEST(CementedBond, TheStableStepCountsTheBondAsStiffAsTheContact) {
  // One free sphere on a fixed one: the step bound is sqrt(m / k) with k = contact + bond.
  World w = one_material_world(contact(kn, 8e4, 0.5, 0, 0));
  w.set_bond_model(0, 0, cemented(1e5, 1e5));
  w.add_sphere({{0, 0, 0}, {}, {}, R, 0, true});
  w.add_sphere({{2 * R, 0, 0}, {}, {}, R, 0, false});
  const double unbonded = w.stable_time_step();
  w.add_bond(0, 1);
  EXPECT_NEAR(w.stable_time_step(), unbonded / std::sqrt(2.0), 1e-12 * unbonded);
}

TEST(CementedBond, TheRuleIsReadFromJsonAndAGivenStiffnessBesideItIsAnErrorNamingIt) {
  using furrow::JsonObject;
  const auto j = nlohmann::json::parse(R"({"stiffness_rule": "contact", "normal_strength_pa": 1e5, "shear_strength_pa": 2e5})");
  const auto b = ParallelBondModel::from_json(JsonObject(j, "bond"));
  EXPECT_TRUE(b.stiffness_from_contact);
  EXPECT_EQ(b.shear_strength_pa, 2e5);
  EXPECT_EQ(ParallelBondModel::from_json(JsonObject(b.to_json(), "again")).to_json(), b.to_json());
  auto both = j;
  both["normal_stiffness_pa_per_m"] = 1e6;
  try {
    ParallelBondModel::from_json(JsonObject(both, "bond"));
    FAIL() << "a given stiffness beside the rule was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("normal_stiffness_pa_per_m"), std::string::npos) << e.what();
  }
  auto bad = j;
  bad["stiffness_rule"] = "pfc";
  EXPECT_THROW(ParallelBondModel::from_json(JsonObject(bad, "bond")), std::exception);
}

TEST(Snapshot, ShowsWhichBondBrokeWhereAndTheToolWhereItIs) {
  // Pair A (ids 0, 1; bond 0) is pulled apart until its bond breaks; pair B (ids 2, 3; bond 1)
  // rests at x = 0, so the sort puts it first in memory: the snapshot's bond ends must follow
  // the particles to their new places. A one-triangle "tool" moves at a known velocity.
  World w = one_material_world(contact(kn, 8e4, 0.5, 0, 0));
  w.set_bond_model(0, 0, bond_model(2e4, 1e12));
  w.add_sphere({{1.0, 0, 0}, {}, {}, R, 0, true});
  w.add_sphere({{1.0 + 2 * R, 0, 0}, {0.05, 0, 0}, {}, R, 0, true});
  w.add_sphere({{0, 0, 0}, {}, {}, R, 0, true});
  w.add_sphere({{2 * R, 0, 0}, {}, {}, R, 0, true});
  w.add_bond(0, 1);
  w.add_bond(2, 3);
  const Vec3 tool_v{0.5, 0, -0.1};
  w.add_mesh({"tool", {{{0, 1, 0}, {0.1, 1, 0}, {0, 1, 0.1}}}, tool_v, {0, 1, 0}, 0});
  w.set_sort_interval(1);
  w.set_time_step(1e-6);
  while (w.bonds().counts().broken_tensile == 0 && w.steps_done() < 200000) w.step();
  w.step(10);
  ASSERT_EQ(w.bonds().counts().broken_tensile, 1u);
  ASSERT_LT(w.index_of(2), w.index_of(0));  // the sort did move pair B ahead

  const auto h5path = temp_path("snapshot_bonds.h5");
  std::vector<SnapshotEntry> index;
  {
    furrow::h5::File f(h5path, furrow::h5::File::Mode::create_truncate);
    index.push_back(write_snapshot(f.root().create_group("snapshots"), 0, w));
  }
  auto xdmf = h5path;
  xdmf.replace_extension(".xdmf");
  write_xdmf(xdmf, h5path.filename().string(), index);
  // Particles: position, radius, velocity, id, bonds_broken; bonds: the positions again, their
  // ends and state; the tool: vertices and triangles.
  EXPECT_EQ(expect_xdmf_matches_h5(xdmf), 10u);

  furrow::h5::File f(h5path, furrow::h5::File::Mode::read_only);
  const auto g = f.root().open_group("snapshots").open_group("000000");
  const auto id = g.read_int64("id");
  const auto ends = g.open_group("bonds").read_int32("particles");
  const auto state = g.open_group("bonds").read_uint8("state");
  ASSERT_EQ(ends.size(), 4u);
  EXPECT_EQ(id[std::size_t(ends[0])], 0);  // bond 0 joins ids 0 and 1, wherever they are now
  EXPECT_EQ(id[std::size_t(ends[1])], 1);
  EXPECT_EQ(id[std::size_t(ends[2])], 2);
  EXPECT_EQ(id[std::size_t(ends[3])], 3);
  EXPECT_EQ(state, (std::vector<std::uint8_t>{1, 0}));  // 1: broken in tension; 0: intact
  const auto broken = g.read_int32("bonds_broken");
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(broken[i], id[i] < 2 ? 1 : 0) << "id " << id[i];
  // The tool where it is: its triangle at time 0 moved by v t (to rounding).
  const auto v = g.open_group("mesh_0").read_doubles("vertices");
  const double t = w.time();
  const double at0[9] = {0, 1, 0, 0.1, 1, 0, 0, 1, 0.1};
  const double shift[3] = {tool_v.x * t, tool_v.y * t, tool_v.z * t};
  ASSERT_EQ(v.size(), 9u);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(v[std::size_t(k)], at0[k] + shift[k % 3], 1e-12) << k;
  EXPECT_EQ(g.open_group("mesh_0").attr_string("name"), "tool");
  std::filesystem::remove(h5path);
  std::filesystem::remove(xdmf);
}
