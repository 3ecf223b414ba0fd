// The band of finer spheres along the tool's path (soil_band.hpp): its strips and levels, the
// checks on its spec, the stiffness rule (a level's contacts x its radius factor, two levels in
// series) as the engine applies it, and the stable step of a world with fine, soft spheres.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/simlink/soil_band.hpp"
#include "../support/doc_blocks.hpp"
#include "helpers.hpp"

using namespace furrow::simlink;
using namespace furrow::simlink::test;

namespace {

BedBand band(double f, double half, double transition, int levels) {
  BedBand b;
  b.radius_factor = f;
  b.half_width_m = half;
  b.transition_m = transition;
  b.transition_levels = levels;
  return b;
}

BedBand parse(const nlohmann::json& j, double width = 0.3, double d_max = 0.036) {
  return BedBand::from_json(furrow::JsonObject(j, "band"), width, d_max);
}

}  // namespace

TEST(SoilBand, StripsCoverTheWidthSymmetricallyWithTheBandOnTheCentreLine) {
  const auto b = band(0.5, 0.06, 0.05, 1);
  ASSERT_EQ(b.levels(), 3);
  EXPECT_DOUBLE_EQ(b.factor(0), 1.0);
  EXPECT_DOUBLE_EQ(b.factor(1), 0.5);
  EXPECT_NEAR(b.factor(2), std::sqrt(0.5), 1e-15);  // one step: geometric between 0.5 and 1
  const auto s = b.strips(0.3);
  // coarse | transition | band | transition | coarse
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0].level, 0);
  EXPECT_EQ(s[1].level, 2);
  EXPECT_EQ(s[2].level, 1);
  EXPECT_EQ(s[3].level, 2);
  EXPECT_EQ(s[4].level, 0);
  EXPECT_DOUBLE_EQ(s[0].y0, 0.0);
  EXPECT_DOUBLE_EQ(s[4].y1, 0.3);
  for (std::size_t k = 1; k < s.size(); ++k) EXPECT_NEAR(s[k].y0, s[k - 1].y1, 1e-15) << k;
  EXPECT_NEAR(s[2].y0, 0.09, 1e-15);
  EXPECT_NEAR(s[2].y1, 0.21, 1e-15);
  EXPECT_NEAR(s[1].y1 - s[1].y0, 0.05, 1e-15);
  EXPECT_EQ(b.level_at(0.15, 0.3), 1);
  EXPECT_EQ(b.level_at(0.089, 0.3), 2);
  EXPECT_EQ(b.level_at(0.02, 0.3), 0);
  EXPECT_EQ(b.level_at(0.25, 0.3), 2);
  // Two transition steps: 0.5^(2/3), 0.5^(1/3), outwards.
  const auto two = band(0.5, 0.04, 0.06, 2);
  EXPECT_NEAR(two.factor(2), std::pow(0.5, 2.0 / 3.0), 1e-15);
  EXPECT_NEAR(two.factor(3), std::pow(0.5, 1.0 / 3.0), 1e-15);
  EXPECT_EQ(two.level_at(0.15 + 0.04 + 0.01, 0.3), 2);
  EXPECT_EQ(two.level_at(0.15 + 0.04 + 0.04, 0.3), 3);
  // No band: one strip of the spec's spheres.
  const BedBand none;
  EXPECT_FALSE(none.on());
  EXPECT_EQ(none.levels(), 1);
  EXPECT_EQ(none.strips(0.3).size(), 1u);
}

TEST(SoilBand, ASpecThatCannotHoldItsSpheresNamesTheKey) {
  const nlohmann::json ok = {{"radius_factor", 0.5}, {"half_width_m", 0.06}, {"transition_m", 0.05},
                             {"transition_levels", 1}};
  const auto b = parse(ok);
  EXPECT_EQ(b.to_json(), ok);
  // The documented example is this band (docs/subsoiler.md, "A band refined at the tine").
  EXPECT_EQ(parse(nlohmann::json::parse(furrow::testing::doc_block("docs/subsoiler.md", "band-example"))).to_json(), ok);
  auto expect_fails = [](nlohmann::json j, const std::string& key) {
    try {
      parse(j);
      ADD_FAILURE() << j.dump() << " was accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  auto j = ok;
  j["radius_factor"] = 1.5;
  expect_fails(j, "radius_factor");
  j = ok;
  j["half_width_m"] = 0.2;  // wider than half the bin
  expect_fails(j, "half_width_m");
  j = ok;
  j["transition_m"] = 0.02;  // a step narrower than one of its spheres (0.71 x 36 mm)
  expect_fails(j, "transition_m");
  j = ok;
  j["transition_m"] = 0.07;  // leaves 20 mm of the spec's 36 mm spheres at each wall
  expect_fails(j, "half_width_m");
  j = ok;
  j["depth_m"] = 0.3;
  expect_fails(j, "depth_m");
}

TEST(SoilBand, LevelsMeetAsTheirHalfSpringsInSeriesAndTheWallTakesTheLevelsFactor) {
  // One coarse and one fine sphere pressed together by delta, and each against a wall: after one
  // step from rest the force on each is the pair's stiffness x its overlap, where a level's
  // stiffness is f x the spec's and two levels meet as 2 k_a k_b / (k_a + k_b). Exact up to
  // rounding (1e-9): the force is read after the first evaluation, before anything moves much.
  const double kn = 4e5, f = 0.5, r = 0.01, delta = 1e-5;
  const auto b = band(f, 0.06, 0, 1);
  World w;
  const auto levels = add_soil_levels(w, b, 2700, contact(kn, 0, 0, 0, 0), ParallelBondModel{});
  ASSERT_EQ(levels.size(), 2u);
  const int wall = w.add_material({"wall", 7850});
  set_soil_levels_contact(w, b, levels, wall, contact(2 * kn, 0, 0, 0, 0));
  w.set_gravity({0, 0, 0});
  SphereSpec coarse, fine;
  coarse.radius = r, coarse.material = levels[0], coarse.position = {0, 0, 0};
  fine.radius = f * r, fine.material = levels[1], fine.position = {r + f * r - delta, 0, 0};
  const auto ic = w.add_sphere(coarse), jf = w.add_sphere(fine);
  w.set_time_step(1e-9);
  w.step(1);
  const double k_pair = 2 * kn * (f * kn) / (kn + f * kn);
  EXPECT_NEAR(w.sphere(ic).force.x, -k_pair * delta, 1e-9 * k_pair * delta);
  EXPECT_NEAR(w.sphere(jf).force.x, k_pair * delta, 1e-9 * k_pair * delta);
  // Each level alone on a wall: the wall's contact x the level's factor.
  World v;
  const auto lv = add_soil_levels(v, b, 2700, contact(kn, 0, 0, 0, 0), ParallelBondModel{});
  const int vw = v.add_material({"wall", 7850});
  set_soil_levels_contact(v, b, lv, vw, contact(2 * kn, 0, 0, 0, 0));
  v.add_wall(plane("floor", {0, 0, 0}, {0, 0, 1}, vw));
  v.set_gravity({0, 0, 0});
  SphereSpec a = coarse, c = fine;
  a.position = {0, 0, r - delta};
  c.position = {1, 0, f * r - delta};
  const auto ia = v.add_sphere(a), ic2 = v.add_sphere(c);
  v.set_time_step(1e-9);
  v.step(1);
  EXPECT_NEAR(v.sphere(ia).force.z, 2 * kn * delta, 1e-9 * kn * delta);
  EXPECT_NEAR(v.sphere(ic2).force.z, 2 * kn * f * delta, 1e-9 * kn * delta);
  // The bond model's stiffness per area goes as 1 / f (its axial stiffness k A as f, with A as f^2).
  ParallelBondModel pb;
  pb.normal_stiffness_pa_per_m = 1e8, pb.shear_stiffness_pa_per_m = 5e7;
  pb.normal_strength_pa = pb.shear_strength_pa = 1e5;
  const auto scaled = bond_at_factor(pb, f);
  EXPECT_DOUBLE_EQ(scaled.normal_stiffness_pa_per_m, 2e8);
  EXPECT_DOUBLE_EQ(scaled.shear_stiffness_pa_per_m, 1e8);
  EXPECT_DOUBLE_EQ(scaled.normal_strength_pa, 1e5);  // strength is a stress: unchanged
}

TEST(SoilBand, TheStableStepIsThePairsOwnAndUnchangedForOneMovingMaterial) {
  const double kn = 4e5, f = 0.5, r = 0.01, rho = 2700;
  const auto b = band(f, 0.06, 0, 1);
  World w;
  const auto levels = add_soil_levels(w, b, rho, contact(kn, 0, 0, 0, 0), ParallelBondModel{});
  SphereSpec coarse, fine;
  coarse.radius = r, coarse.material = levels[0], coarse.position = {0, 0, 0};
  fine.radius = f * r, fine.material = levels[1], fine.position = {1, 0, 0};
  w.add_sphere(coarse);
  w.add_sphere(fine);
  // The fine sphere's mass on the fine pairs' stiffness (f kn) or on the mixed one (2 f/(1+f) kn),
  // whichever is shorter: the mixed one. Undamped: sqrt(m / k) exactly.
  const double m_fine = sphere_mass(rho, f * r), m_coarse = sphere_mass(rho, r);
  const double mixed = std::sqrt(m_fine / (2 * f / (1 + f) * kn));
  EXPECT_NEAR(w.stable_time_step(), mixed, 1e-12 * mixed);
  EXPECT_GT(w.stable_time_step(), std::sqrt(m_fine / kn));  // the old bound: fine mass, coarse stiffness
  EXPECT_LT(w.stable_time_step(), std::sqrt(m_coarse / kn));
  // One moving material: the lightest sphere on the stiffest contact, as before.
  World one = one_material_world(contact(kn, 0, 0, 0, 0), rho);
  SphereSpec s = coarse;
  s.material = 0;
  one.add_sphere(s);
  EXPECT_DOUBLE_EQ(one.stable_time_step(), std::sqrt(m_coarse / kn));
}
