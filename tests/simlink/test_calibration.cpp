// The strength search on a draft law given in closed form (a power law with or without the
// replicas' scatter), so that its answer is known: it must land on the strength that gives the
// target, within the tolerance it was given, in few trials; and refuse targets out of reach.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "../support/doc_blocks.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/simlink/calibration.hpp"

using namespace furrow::simlink;

namespace {

// Draft of a soil: a cohesionless part plus a cohesive part growing as S^0.9 (near the slope of
// the quick probe's 552 / 1465 N at 1e5 / 3e5 Pa).
double law(double s) { return 300.0 + 0.2 * std::pow(s, 0.9); }

TrialFn exact(int& calls) {
  return [&calls](double s, int) {
    ++calls;
    StrengthTrial t;
    t.replica_means_n = {law(s)};
    t.replica_levels_off = {true};
    return t;
  };
}

}  // namespace

TEST(Calibration, FindsTheStrengthThatGivesTheTargetWithinItsTolerance) {
  for (double s_true : {2e4, 3e5, 2.5e6}) {
    CalibrationSettings cs;
    cs.target_n = law(s_true);
    int calls = 0;
    const auto r = calibrate_strength(cs, exact(calls));
    EXPECT_TRUE(r.converged) << r.stop_reason;
    EXPECT_LE(std::abs(r.chosen().mean_n - cs.target_n), cs.relative_tolerance * cs.target_n);
    // The draft is within 3 %, so (slope 0.9 at most in log-log) the strength within ~3.5 %.
    EXPECT_NEAR(std::log(r.strength_pa), std::log(s_true), 0.04) << s_true;
    EXPECT_LE(calls, cs.max_trials);
    EXPECT_EQ(std::size_t(calls), r.trials.size());
  }
}

namespace {
// A draft that is a power law of the strength, slope 1.3 (docs/calibration.md: 1.2-1.4), through
// the quick probe's 1781 N at 3e5 Pa.
double power_law(double s) { return 1781.0 * std::pow(s / 3e5, 1.3); }

int trials_to(double (*draft)(double), double s_true, double first, CalibrationResult* out = nullptr) {
  CalibrationSettings cs;
  cs.target_n = draft(s_true);
  cs.first_strength_pa = first;
  int calls = 0;
  const auto r = calibrate_strength(cs, [&](double s, int) {
    ++calls;
    StrengthTrial t;
    t.replica_means_n = {draft(s)};
    t.replica_levels_off = {true};
    return t;
  });
  EXPECT_TRUE(r.converged) << r.stop_reason;
  EXPECT_EQ(std::size_t(calls), r.trials.size());
  if (out) *out = r;
  return calls;
}
}  // namespace

TEST(Calibration, StartedFromAModelNearTheAnswerAPowerLawDraftTakesOneOrTwoTrials) {
  for (double s_true : {4e4, 5.94e5, 3e6}) {
    SCOPED_TRACE(s_true);
    EXPECT_EQ(trials_to(power_law, s_true, 1.01 * s_true), 1) << "a start within the tolerance is the answer";
    // Off by half (a model calibrated for another target): one scaling step lands on it.
    for (double off : {0.5, 0.8, 1.3, 2.0}) {
      CalibrationResult r;
      EXPECT_LE(trials_to(power_law, s_true, off * s_true, &r), 2) << off;
      EXPECT_NEAR(std::log(r.strength_pa), std::log(s_true), 0.03) << off;
    }
  }
}

TEST(Calibration, FromTheDefaultStartItTakesNoMoreTrialsThanTheFixedFactorBracketDid) {
  // The trials the search took before issue 37 (a factor 3 a step from 3e5 Pa, then Illinois),
  // counted on the same two laws with that code.
  struct Case {
    double s_true;
    int before;
  };
  const std::vector<Case> cases = {{2e3, 7},   {1e4, 6},   {2e4, 5},    {5e4, 4},   {1e5, 2},   {2e5, 3},   {3.3e5, 3},
                                   {5e5, 3},   {5.94e5, 3}, {8e5, 3},    {1.5e6, 4}, {2.5e6, 4}, {5e6, 5}};
  int before = 0, now_power = 0, now_law = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.s_true);
    const int p = trials_to(power_law, c.s_true, 3e5), l = trials_to(law, c.s_true, 3e5);
    EXPECT_LE(p, c.before);
    // On the other law (slope 0.9, not the prior's 1.3) too, but where the old factor 3 landed
    // on the answer itself (1e5 = 3e5 / 3: two trials by luck) the scaling step needs a third.
    EXPECT_LE(l, c.s_true == 1e5 ? 3 : c.before);
    // Within one step's reach (bracket_factor^2 = 9 either way), one scaling step lands there.
    if (c.s_true >= 3e5 / 9 && c.s_true <= 3e5 * 9) {
      EXPECT_LE(p, 2) << "a power law of the prior's slope";
    }
    before += c.before, now_power += p, now_law += l;
  }
  EXPECT_LT(now_power, before);
  EXPECT_LT(now_law, before);
  std::printf("trials from 3e5 Pa over %zu targets: %d before, now %d (power law 1.3), %d (300 + 0.2 S^0.9)\n", cases.size(),
              before, now_power, now_law);
}

TEST(Calibration, WithScatterTheTargetInsideTwoStandardErrorsIsEnough) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.04);  // 4 % scatter between beds
  CalibrationSettings cs;
  cs.target_n = law(5e5);
  cs.relative_tolerance = 0.0;  // only the scatter decides
  const auto r = calibrate_strength(cs, [&](double s, int) {
    StrengthTrial t;
    for (int k = 0; k < 3; ++k) t.replica_means_n.push_back(law(s) * (1 + noise(rng)));
    t.replica_levels_off = {true, true, true};
    return t;
  });
  ASSERT_TRUE(r.converged) << r.stop_reason;
  const auto& t = r.chosen();
  EXPECT_GT(t.sem_n, 0.0);
  EXPECT_LE(std::abs(t.mean_n - cs.target_n), 2 * t.sem_n);
}

TEST(Calibration, ATargetBelowTheWeakestBondOrAboveTheStrongestIsAnErrorGivingTheRange) {
  int calls = 0;
  CalibrationSettings cs;
  cs.max_trials = 20;
  cs.target_n = 100;  // below the cohesionless 300 N
  try {
    calibrate_strength(cs, exact(calls));
    FAIL() << "an unreachable target was calibrated";
  } catch (const UnreachableTarget& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("below"), std::string::npos) << m;
    EXPECT_NE(m.find("reachable"), std::string::npos) << m;
    EXPECT_NE(m.find("1e+03 Pa"), std::string::npos) << m;  // the weakest strength tried
  }
  cs.target_n = 10 * law(cs.strength_max_pa);
  try {
    calibrate_strength(cs, exact(calls));
    FAIL() << "an unreachable target was calibrated";
  } catch (const UnreachableTarget& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("above"), std::string::npos) << m;
    EXPECT_NE(m.find("1e+07 Pa"), std::string::npos) << m;
  }
}

TEST(Calibration, AResumedSearchRetracesItsStepsWithoutRunningTheKnownTrials) {
  CalibrationSettings cs;
  cs.target_n = law(8e5);
  int calls = 0;
  std::vector<StrengthTrial> saved;
  const auto whole = calibrate_strength(cs, exact(calls), {}, [&](const StrengthTrial& t, int) { saved.push_back(t); });
  ASSERT_GE(saved.size(), 3u);
  // Killed after two trials: those two are known, the rest is run.
  std::vector<StrengthTrial> known(saved.begin(), saved.begin() + 2);
  int calls2 = 0;
  const auto resumed = calibrate_strength(cs, exact(calls2), known);
  EXPECT_EQ(resumed.strength_pa, whole.strength_pa);
  EXPECT_EQ(resumed.trials.size(), whole.trials.size());
  EXPECT_EQ(std::size_t(calls2), whole.trials.size() - 2);
}

TEST(Calibration, TheCementedPresetKeepsEverythingButTheBond) {
  SimPreset base;
  base.name = "quick";
  base.bed.bond.radius_multiplier = 1.0;
  base.bed.bond.normal_stiffness_pa_per_m = 1e6;
  base.bed.soil.contact_normal_stiffness_n_per_m = 4e5;
  base.travel_m = 0.7;
  const SimPreset p = cemented_preset(base, 2.5e5);
  EXPECT_TRUE(p.bed.bond.stiffness_from_contact);
  EXPECT_EQ(p.bed.bond.normal_strength_pa, 2.5e5);
  EXPECT_EQ(p.bed.bond.shear_strength_pa, 2.5e5);
  EXPECT_EQ(p.bed.soil.contact_normal_stiffness_n_per_m, 4e5);
  EXPECT_EQ(p.travel_m, 0.7);
  EXPECT_GT(p.rest_before_bonding_s, 0.0);
  EXPECT_EQ(p.name, "quick-cemented-2.5e+05");
  // The bed (its hash leaves the bond out) is the base's: no new bed per strength tried.
  EXPECT_EQ(p.bed.hash(), base.bed.hash());
}

// The cohesive soil is calibrated on quick-long by default: quick's soil, contacts, spheres and
// tool on a bin twice as long, where its draft levels off (docs/subsoiler.md, "A bin long enough
// to level off"), with the active window and the stopping rule that the measured table used;
// the cemented soil stays on quick, where its figures were made.
TEST(Calibration, TheCohesiveSoilIsCalibratedOnQuicksSoilInALongerBinWithTheWindowOn) {
  EXPECT_STREQ(default_base_preset(SoilLaw::cohesive), "quick-long");
  EXPECT_STREQ(default_base_preset(SoilLaw::cemented), "quick");
  EXPECT_EQ(default_base_preset(kDefaultSoilLaw), std::string("quick-long"));
  const SimPreset quick = SimPreset::load("quick"), longer = SimPreset::load("quick-long");
  EXPECT_EQ(longer.name, "quick-long");
  // The same soil: everything but the bin's length and the spheres poured into it.
  EXPECT_DOUBLE_EQ(longer.bed.bin_size_m.x, 2 * quick.bed.bin_size_m.x);
  EXPECT_EQ(longer.bed.count, 2 * quick.bed.count);
  auto same_soil = [](SimPreset p) {
    p.bed.bin_size_m.x = 1;
    p.bed.count = 1;
    return p.bed.to_json().dump();
  };
  EXPECT_EQ(same_soil(longer), same_soil(quick));
  EXPECT_EQ(longer.tool.to_json().dump(), quick.tool.to_json().dump());
  EXPECT_EQ(longer.tool_contact.to_json().dump(), quick.tool_contact.to_json().dump());
  // What makes the pass: 1.3 m of travel, the window of the measured table, the rule from 0.9 m.
  EXPECT_DOUBLE_EQ(longer.travel_m, 1.3);
  EXPECT_TRUE(longer.active_window.enabled);
  EXPECT_DOUBLE_EQ(longer.active_window.reach_m, 0.15);
  EXPECT_DOUBLE_EQ(longer.active_window.ahead_m, 0.3);
  EXPECT_TRUE(longer.stop_rule.enabled);
  EXPECT_DOUBLE_EQ(longer.stop_rule.min_travel_m, 0.9);
  EXPECT_TRUE(longer.steady_from_engagement);
  EXPECT_FALSE(quick.steady_from_engagement);
  // The window's reach ahead of the point stays inside the bin at the end of the travel.
  EXPECT_LE(longer.start_clearance_m + longer.travel_m + longer.active_window.ahead_m, longer.bed.bin_size_m.x);
  // The calibrated soil keeps them (the calibration adds a stopping rule only where none is).
  const SimPreset soil = cohesive_preset(longer, 1.2e5);
  EXPECT_TRUE(soil.active_window.enabled);
  EXPECT_DOUBLE_EQ(soil.stop_rule.min_travel_m, 0.9);
  EXPECT_TRUE(soil.steady_from_engagement);
  EXPECT_EQ(soil.name, "quick-long-cohesive-1.2e+05");
  EXPECT_FALSE(quick.active_window.enabled);  // quick is as it was
}

TEST(Calibration, TheCohesivePresetHasItsCohesionInTheContactsAndNoBonds) {
  SimPreset base = SimPreset::load("test");
  base.name = "quick";
  base.bed.soil.friction = 0.93;
  const SimPreset p = cohesive_preset(base, 1.2e5);
  EXPECT_FALSE(p.install_bonds);
  EXPECT_EQ(p.bed.soil.cohesion_pa, 1.2e5);
  EXPECT_EQ(p.bed.soil.rolling_friction, cohesive_soil_fixed().rolling_friction);
  EXPECT_EQ(p.bed.soil.cohesion_radius_multiplier, cohesive_soil_fixed().cohesion_radius_multiplier);
  EXPECT_EQ(p.bed.soil.friction, 0.93);  // not fitted: the base's
  EXPECT_EQ(p.bed.wall.cohesion_pa, 0.0);  // the soil's own contacts only
  EXPECT_GT(p.rest_before_bonding_s, 0.0);
  EXPECT_TRUE(p.stop_rule.enabled);
  EXPECT_EQ(p.name, "quick-cohesive-1.2e+05");
  EXPECT_EQ(p.bed.hash(), base.bed.hash());  // the same bed: the cohesion is switched on after it settles
  // Written and read back, it is the same soil and says which law it is.
  const SimPreset back = SimPreset::from_json(p.to_json(), "round trip", {});
  EXPECT_EQ(back.to_json().dump(), p.to_json().dump());
  EXPECT_EQ(soil_law_of(back), SoilLaw::cohesive);
  EXPECT_EQ(soil_law_of(cemented_preset(base, 2e5)), SoilLaw::cemented);
  EXPECT_FALSE(soil_law_of(base).has_value());
  EXPECT_EQ(soil_law_preset(SoilLaw::cohesive, base, 3e4).bed.soil.cohesion_pa, 3e4);
  EXPECT_EQ(soil_law_preset(SoilLaw::cemented, base, 3e4).bed.bond.normal_strength_pa, 3e4);
  EXPECT_EQ(kDefaultSoilLaw, SoilLaw::cohesive);
  try {
    parse_soil_law("bonded", "--soil-law");
    FAIL() << "no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--soil-law: unknown soil law 'bonded'"), std::string::npos) << e.what();
  }
}

TEST(Calibration, TheDocumentedCementedBondReadsAsTheRule) {
  const auto j = nlohmann::json::parse(furrow::testing::doc_block("docs/calibration.md", "cemented-bond-example"));
  const auto b = ParallelBondModel::from_json(furrow::JsonObject(j, "docs/calibration.md"));
  EXPECT_TRUE(b.stiffness_from_contact);
  EXPECT_EQ(b.normal_strength_pa, 6e5);
  EXPECT_EQ(b.shear_strength_pa, b.normal_strength_pa);
}
