// The virtual soil laboratory (docs/soil-tests.md): the Mohr-Coulomb fit against closed form,
// and the triaxial cell on small specimens of the `quick` soil. The specimens are small (600-900
// spheres, a few seconds each) so the whole file stays under two minutes on two cores; the
// figures in the doc come from 5 000-sphere specimens.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include <sstream>

#include "furrow/common/error.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/simlink/calibration.hpp"
#include "furrow/simlink/soil_test.hpp"
#include "../support/doc_blocks.hpp"
#include "../support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::simlink;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// sigma_1f of a Mohr-Coulomb soil: sigma_3 N_phi + 2 c sqrt(N_phi).
double sigma1_failure(double sigma3, double c, double phi_deg) {
  const double n = std::pow(std::tan((45 + phi_deg / 2) * kDeg), 2);
  return sigma3 * n + 2 * c * std::sqrt(n);
}

SimPreset quick() { return SimPreset::load("quick"); }

SimPreset quick_cemented(double strength_pa) {
  SimPreset p = quick();
  p.bed.bond.stiffness_from_contact = true;
  p.bed.bond.normal_stiffness_pa_per_m = p.bed.bond.shear_stiffness_pa_per_m = 0;
  p.bed.bond.normal_strength_pa = p.bed.bond.shear_strength_pa = strength_pa;
  return p;
}

TriaxialSpec small(std::vector<double> confining, std::int64_t spheres = 700) {
  TriaxialSpec t;
  t.confining_kpa = std::move(confining);
  t.sample.spheres = spheres;
  t.final_axial_strain = 0.06;  // past the peak of these soils (2-4 % strain), not to 15 %
  t.curve_points = 60;
  return t;
}

}  // namespace

TEST(MohrCoulomb, TriaxialFitRecoversTheEnvelopeOfExactPeaks) {
  // The reference's worked figures: c = 20 kPa, phi = 35 deg gives deviators of 211 / 346 /
  // 480 kPa at 50 / 100 / 150 kPa. Exact points: c and phi back to 1e-9, residual 0.
  const std::vector<double> s3{50, 100, 150};
  std::vector<double> s1;
  for (const double s : s3) s1.push_back(sigma1_failure(s, 20, 35));
  EXPECT_NEAR(s1[0] - 50, 211, 1);
  EXPECT_NEAR(s1[1] - 100, 346, 1);
  EXPECT_NEAR(s1[2] - 150, 480, 1);
  const auto f = fit_triaxial_envelope(s3, s1);
  EXPECT_NEAR(f.cohesion_kpa, 20, 1e-9);
  EXPECT_NEAR(f.friction_angle_deg, 35, 1e-9);
  EXPECT_NEAR(f.residual_kpa, 0, 1e-9);
  EXPECT_EQ(f.points, 3u);
}

TEST(MohrCoulomb, ShearFitRecoversTheEnvelopeAndScatterShowsInTheResidual) {
  const std::vector<double> sn{25, 50, 100};
  std::vector<double> tau;
  for (const double s : sn) tau.push_back(12 + s * std::tan(30 * kDeg));
  auto f = fit_shear_envelope(sn, tau);
  EXPECT_NEAR(f.cohesion_kpa, 12, 1e-9);
  EXPECT_NEAR(f.friction_angle_deg, 30, 1e-9);
  tau[1] += 3;  // one point off the line: a residual and a standard error appear
  f = fit_shear_envelope(sn, tau);
  EXPECT_GT(f.residual_kpa, 0.5);
  EXPECT_GT(f.cohesion_se_kpa, 0.5);
}

TEST(MohrCoulomb, OnePressureCannotSeparateCohesionFromFriction) {
  try {
    fit_triaxial_envelope({50, 50}, {200, 210});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("two or more distinct pressures"), std::string::npos) << e.what();
  }
}

namespace {
// A triaxial curve that rises to the peak of one Mohr-Coulomb soil (c, phi) at 3 % strain and
// falls to the plateau of another (the residual soil) from 9 % on, to 15 %: its peak and its
// residual (the mean over the last tenth of the strain, as the cell computes it) are exactly
// those soils' deviators.
TriaxialCurve two_soil_curve(double s3, double c, double phi, double c_r, double phi_r) {
  TriaxialCurve k;
  k.confining_kpa = s3;
  const double q_peak = sigma1_failure(s3, c, phi) - s3, q_res = sigma1_failure(s3, c_r, phi_r) - s3;
  for (int i = 0; i <= 150; ++i) {
    const double e = 0.001 * i;
    const double q = e <= 0.03 ? q_peak * e / 0.03 : e >= 0.09 ? q_res : q_peak + (q_res - q_peak) * (e - 0.03) / 0.06;
    k.axial_strain.push_back(e), k.deviator_kpa.push_back(q);
  }
  k.peak_deviator_kpa = q_peak;
  k.axial_strain_at_peak = 0.03;
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < k.axial_strain.size(); ++i)
    if (k.axial_strain[i] >= 0.9 * 0.15) sum += k.deviator_kpa[i], ++n;
  k.residual_deviator_kpa = sum / n;
  k.residual_after_peak = true;
  return k;
}
}  // namespace

TEST(MohrCoulomb, ResidualEnvelopeRecoversThePlateausSoilBesideThePeaks) {
  // Peaks of c = 20 kPa, phi = 35 deg; plateaus of a remoulded soil, c = 2 kPa, phi = 31 deg.
  std::vector<TriaxialCurve> tests;
  for (const double s3 : {50.0, 100.0, 150.0}) tests.push_back(two_soil_curve(s3, 20, 35, 2, 31));
  for (const auto& k : tests) {
    EXPECT_NEAR(k.residual_deviator_kpa, sigma1_failure(k.confining_kpa, 2, 31) - k.confining_kpa, 1e-9);
    EXPECT_LE(k.residual_deviator_kpa, k.peak_deviator_kpa);  // a mean of the curve is never above its largest value
  }
  const auto peak = peak_envelope(tests), res = residual_envelope(tests);
  ASSERT_TRUE(peak && res);
  EXPECT_NEAR(peak->cohesion_kpa, 20, 1e-9);
  EXPECT_NEAR(peak->friction_angle_deg, 35, 1e-9);
  EXPECT_NEAR(res->cohesion_kpa, 2, 1e-9);
  EXPECT_NEAR(res->friction_angle_deg, 31, 1e-9);
  EXPECT_NEAR(res->residual_kpa, 0, 1e-9);
  EXPECT_EQ(res->points, 3u);
  // One pressure: no envelope of either kind.
  EXPECT_FALSE(residual_envelope(std::vector<TriaxialCurve>{tests[0]}));
  EXPECT_FALSE(peak_envelope(std::vector<TriaxialCurve>{tests[0]}));

  // The shear box's plateaus on tau = 1.5 + sigma_n tan(28 deg), its peaks on another line.
  std::vector<ShearCurve> box;
  for (const double sn : {25.0, 50.0, 100.0}) {
    ShearCurve k;
    k.normal_kpa = sn;
    k.peak_shear_kpa = 40 + sn * std::tan(36 * kDeg);
    k.residual_shear_kpa = 1.5 + sn * std::tan(28 * kDeg);
    box.push_back(k);
  }
  const auto bp = peak_envelope(box), br = residual_envelope(box);
  ASSERT_TRUE(bp && br);
  EXPECT_NEAR(bp->cohesion_kpa, 40, 1e-9);
  EXPECT_NEAR(bp->friction_angle_deg, 36, 1e-9);
  EXPECT_NEAR(br->cohesion_kpa, 1.5, 1e-9);
  EXPECT_NEAR(br->friction_angle_deg, 28, 1e-9);
}

TEST(MohrCoulomb, ResidualEnvelopeIsInTheSummaryAndTheFile) {
  // What the cell's result writes: both envelopes in the JSON, and as the file's root
  // attributes (docs/soil-tests.md lists them).
  TriaxialResult r;
  r.preset = "made up";
  for (const double s3 : {50.0, 100.0, 150.0}) {
    auto k = two_soil_curve(s3, 20, 35, 2, 31);
    for (const double e : k.axial_strain) {
      k.volumetric_strain.push_back(-e / 3);
      k.sigma3_kpa.push_back(s3);
      k.bonds_broken.push_back(0);
    }
    for (const double q : k.deviator_kpa) k.sigma1_kpa.push_back(s3 + q);
    r.tests.push_back(k);
  }
  r.mohr_coulomb = peak_envelope(r.tests);
  r.mohr_coulomb_residual = residual_envelope(r.tests);
  const auto j = r.to_json();
  ASSERT_TRUE(j.at("mohr_coulomb").is_object());
  ASSERT_TRUE(j.at("mohr_coulomb_residual").is_object());
  EXPECT_NEAR(j["mohr_coulomb_residual"]["cohesion_kpa"].get<double>(), 2, 1e-9);
  EXPECT_NEAR(j["mohr_coulomb_residual"]["friction_angle_deg"].get<double>(), 31, 1e-9);
  EXPECT_EQ(j["mohr_coulomb_residual"]["points"], 3);
  EXPECT_EQ(j["tests"][0]["residual_after_peak"], true);
  for (const char* k : {"residual_kpa", "cohesion_se_kpa"}) EXPECT_TRUE(j["mohr_coulomb_residual"].contains(k)) << k;

  furrow::testing::TempDir dir;
  const auto file = dir.file("t.h5");
  r.write_h5(file);
  h5::File f(file, h5::File::Mode::read_only);
  std::istringstream names(furrow::testing::doc_block("docs/soil-tests.md", "soiltest-h5-root-attributes"));
  std::string name;
  int n = 0;
  while (std::getline(names, name)) {
    EXPECT_TRUE(f.root().has_attr(name)) << name;
    ++n;
  }
  EXPECT_EQ(n, 8);
  EXPECT_NEAR(f.root().attr_double("peak_cohesion_kpa"), 20, 1e-9);
  EXPECT_NEAR(f.root().attr_double("peak_friction_angle_deg"), 35, 1e-9);
  EXPECT_NEAR(f.root().attr_double("residual_cohesion_kpa"), 2, 1e-9);
  EXPECT_NEAR(f.root().attr_double("residual_friction_angle_deg"), 31, 1e-9);
  EXPECT_EQ(nlohmann::json::parse(f.root().attr_string("summary_json")), j);
  // One pressure: null fits, and no c or phi attributes.
  TriaxialResult one = r;
  one.tests.resize(1);
  one.mohr_coulomb = peak_envelope(one.tests);
  one.mohr_coulomb_residual = residual_envelope(one.tests);
  EXPECT_TRUE(one.to_json().at("mohr_coulomb_residual").is_null());
  one.write_h5(dir.file("one.h5"));
  h5::File g(dir.file("one.h5"), h5::File::Mode::read_only);
  EXPECT_FALSE(g.root().has_attr("residual_cohesion_kpa"));
  EXPECT_FALSE(g.root().has_attr("peak_cohesion_kpa"));
}

TEST(SoilTriaxial, BadInputNamesTheField) {
  const SimPreset p = quick();
  // Each case changes one field of a default spec (a fresh one each time).
  auto expect_error = [&](const std::function<void(TriaxialSpec&)>& change, const std::string& field) {
    TriaxialSpec t;
    change(t);
    try {
      validate(p, t);
      FAIL() << "expected an error naming " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect_error([](TriaxialSpec& t) { t.confining_kpa = {25, -50}; }, "confining_kpa");
  expect_error([](TriaxialSpec& t) { t.confining_kpa = {0}; }, "confining_kpa");
  expect_error([](TriaxialSpec& t) { t.confining_kpa.clear(); }, "confining_kpa");
  expect_error(
      [](TriaxialSpec& t) {
        t.sample.bonds = "none";
        t.sample.bond_strength_pa = 1e5;  // a bonded test's field on an unbonded specimen
      },
      "bond_strength_pa");
  expect_error([](TriaxialSpec& t) { t.sample.bonds = "glued"; }, "bonds");
  expect_error([](TriaxialSpec& t) { t.final_axial_strain = 0; }, "final_axial_strain");
  expect_error([](TriaxialSpec& t) { t.sample.spheres = 3; }, "spheres");
  expect_error([](TriaxialSpec& t) { t.sample.bonding_pressure_kpa = -1; }, "bonding_pressure_kpa");
  TriaxialSpec t;
  t.sample.bonding_pressure_kpa = -1;
  EXPECT_THROW(run_triaxial(p, t), Error);  // run_triaxial checks too, before any work
}

TEST(SoilTriaxial, ServoHoldsTheConfiningPressureAndHalfTheRateGivesTheSamePeak) {
  // Quasi-static check: halving the strain rate changes the peak by less than the scatter
  // between two specimens (seeds) at the same rate, and by less than 10 % in any case.
  const SimPreset p = quick_cemented(3e5);
  TriaxialSpec a = small({50}, 900);
  const auto r1 = run_triaxial(p, a);
  a.sample.seed = 2;
  const auto r2 = run_triaxial(p, a);
  a.sample.seed = 1;
  a.strain_rate_per_s = 0.5 * r1.tests[0].strain_rate_per_s;
  const auto slow = run_triaxial(p, a);
  for (const auto* r : {&r1, &r2, &slow}) {
    const auto& c = r->tests[0];
    EXPECT_LT(c.servo_max_error, 0.02) << "confining pressure not held within 2 %";
    EXPECT_LT(c.axial_strain_at_peak, 0.055) << "no peak before the end of loading";
    EXPECT_GT(c.bonds_broken.back(), 0);
    EXPECT_NEAR(c.inertial_number, c.strain_rate_per_s * r->sample.mean_diameter_m * std::sqrt(2760.0 / 50e3), 1e-12);
  }
  EXPECT_NEAR(r1.tests[0].inertial_number, 1e-3, 1e-12);
  const double peak = r1.tests[0].peak_deviator_kpa, scatter = std::abs(r2.tests[0].peak_deviator_kpa - peak);
  const double change = std::abs(slow.tests[0].peak_deviator_kpa - peak);
  std::printf("peak q: %.1f kPa (seed 1), %.1f (seed 2), %.1f (seed 1, half the rate)\n", peak, r2.tests[0].peak_deviator_kpa,
              slow.tests[0].peak_deviator_kpa);
  EXPECT_LT(change, std::max(scatter, 0.03 * peak));
  EXPECT_LT(change, 0.10 * peak);
}

TEST(SoilTriaxial, UnbondedSoilHasNoCohesionAndItsFrictionAngleGrowsWithContactFriction) {
  // c of an unbonded specimen: zero within three standard errors of the fit (three points leave
  // one degree of freedom, so its standard error is itself rough) plus 2 kPa (a granular soil's
  // envelope curves a little over 25-100 kPa, which a straight line reads as an intercept of a
  // few kPa, either sign). The weakest bonded soil below has c near 18 kPa.
  double last_phi = 0;
  for (const double mu : {0.1, 0.4, 0.93}) {
    TriaxialSpec t = small({25, 50, 100});
    t.sample.bonds = "none";
    t.sample.friction = mu;
    const auto r = run_triaxial(quick(), t);
    ASSERT_TRUE(r.mohr_coulomb);
    const auto& f = *r.mohr_coulomb;
    std::printf("unbonded, friction %.2f: c = %.2f kPa (se %.2f), phi = %.1f deg, residual %.2f kPa, porosity %.3f\n", mu,
                f.cohesion_kpa, f.cohesion_se_kpa, f.friction_angle_deg, f.residual_kpa, r.sample.porosity);
    EXPECT_LT(std::abs(f.cohesion_kpa), 3 * f.cohesion_se_kpa + 2.0);
    EXPECT_GT(f.friction_angle_deg, last_phi + 1.0) << "phi does not grow with the contact friction";
    EXPECT_EQ(r.sample.bonds, 0u);
    last_phi = f.friction_angle_deg;
  }
}

TEST(SoilTriaxial, CohesionGrowsWithBondStrengthOverADecade) {
  double last_c = -1e9;
  for (const double s : {1e5, 3e5, 1e6}) {
    const auto r = run_triaxial(quick_cemented(s), small({25, 100}));
    ASSERT_TRUE(r.mohr_coulomb);
    ASSERT_TRUE(r.mohr_coulomb_residual);
    std::printf("cemented, strength %.0e Pa: c = %.1f kPa, phi = %.1f deg; residual c = %.1f kPa, phi = %.1f deg; %zu bonds\n", s,
                r.mohr_coulomb->cohesion_kpa, r.mohr_coulomb->friction_angle_deg, r.mohr_coulomb_residual->cohesion_kpa,
                r.mohr_coulomb_residual->friction_angle_deg, r.sample.bonds);
    // The plateau is a mean of the curve, so never above its peak; the envelope over the
    // plateaus is a fit of its own (no order with the peaks' is guaranteed), finite.
    for (const auto& k : r.tests) EXPECT_LE(k.residual_deviator_kpa, k.peak_deviator_kpa);
    EXPECT_TRUE(std::isfinite(r.mohr_coulomb_residual->cohesion_kpa));
    EXPECT_TRUE(std::isfinite(r.mohr_coulomb_residual->friction_angle_deg));
    EXPECT_EQ(r.mohr_coulomb_residual->points, 2u);
    EXPECT_GT(r.sample.bonds, r.sample.spheres);  // a bonded specimen: more bonds than spheres
    EXPECT_GT(r.mohr_coulomb->cohesion_kpa, last_c + 2.0);
    last_c = r.mohr_coulomb->cohesion_kpa;
  }
}

TEST(SoilTriaxial, TheCohesiveSoilHasNoBondsYetItsContactsGiveItCohesionThatSurvivesFailure) {
  // The cohesive soil at the default's order of cohesion: no bond in the specimen, a peak c well
  // above the unbonded soil's few kPa (the test above), and a residual c that is a sizeable share
  // of it: the bridges re-form, so the failed soil keeps cohesion (the cemented soil keeps
  // about 3 %, docs/calibration.md).
  const auto r = run_triaxial(cohesive_preset(quick(), 1.2e5), small({25, 100}));
  ASSERT_TRUE(r.mohr_coulomb);
  ASSERT_TRUE(r.mohr_coulomb_residual);
  std::printf("cohesive, 1.2e5 Pa: c = %.1f kPa, phi = %.1f deg; residual c = %.1f kPa, phi = %.1f deg\n",
              r.mohr_coulomb->cohesion_kpa, r.mohr_coulomb->friction_angle_deg, r.mohr_coulomb_residual->cohesion_kpa,
              r.mohr_coulomb_residual->friction_angle_deg);
  EXPECT_EQ(r.sample.bonds, 0u);
  EXPECT_GT(r.mohr_coulomb->cohesion_kpa, 10.0);
  EXPECT_GT(r.mohr_coulomb_residual->cohesion_kpa, 0.2 * r.mohr_coulomb->cohesion_kpa);
}

TEST(SoilShear, BoxHoldsItsSpheresAndNormalStressAndBondsAddCohesion) {
  // Two normal stresses each, an unbonded and a cemented specimen of the quick soil: the top
  // servo holds sigma_n within 2 %, no sphere leaves its half (the lips close the openings),
  // the cemented one's shear stress peaks before the end, and the bonds add cohesion (c of the cemented soil above
  // the unbonded one's by more than the unbonded one's own size plus 5 kPa).
  ShearBoxSpec t;
  t.normal_kpa = {25, 100};
  t.sample.spheres = 800;
  t.final_displacement_ratio = 0.08;
  t.curve_points = 60;
  ShearBoxSpec loose = t;
  loose.sample.bonds = "none";
  const auto u = run_shear_box(quick(), loose);
  const auto c = run_shear_box(quick_cemented(3e5), t);
  for (const auto* r : {&u, &c}) {
    ASSERT_TRUE(r->mohr_coulomb);
    ASSERT_TRUE(r->mohr_coulomb_residual);
    EXPECT_TRUE(std::isfinite(r->mohr_coulomb_residual->cohesion_kpa));
    EXPECT_TRUE(std::isfinite(r->mohr_coulomb_residual->friction_angle_deg));
    std::printf("shear box, %s: residual c = %.1f kPa, phi = %.1f deg\n", r->sample.bonds ? "cemented 3e5 Pa" : "unbonded",
                r->mohr_coulomb_residual->cohesion_kpa, r->mohr_coulomb_residual->friction_angle_deg);
    std::printf("shear box, %s: c = %.1f kPa, phi = %.1f deg, porosity %.3f\n", r->sample.bonds ? "cemented 3e5 Pa" : "unbonded",
                r->mohr_coulomb->cohesion_kpa, r->mohr_coulomb->friction_angle_deg, r->sample.porosity);
    for (const auto& k : r->tests) {
      EXPECT_LT(k.servo_max_error, 0.02);
      EXPECT_EQ(k.spheres_outside, 0u);
      // A cemented specimen fails brittle: its peak comes well before the end (an unbonded one
      // may still harden at 8 % of the side).
      if (r->sample.bonds) {
        EXPECT_LT(k.displacement_at_peak_m, 0.95 * k.displacement_m.back());
      }
      EXPECT_GT(k.peak_shear_kpa, 0.2 * k.normal_kpa);
      EXPECT_LE(k.residual_shear_kpa, k.peak_shear_kpa);
    }
  }
  EXPECT_EQ(u.sample.bonds, 0u);
  EXPECT_GT(c.sample.bonds, c.sample.spheres);
  EXPECT_GT(c.mohr_coulomb->cohesion_kpa, std::abs(u.mohr_coulomb->cohesion_kpa) + 5.0);
}

TEST(SoilShear, BadInputNamesTheField) {
  ShearBoxSpec t;
  t.normal_kpa = {-10};
  try {
    validate(quick(), t);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("normal_kpa"), std::string::npos) << e.what();
  }
  ShearBoxSpec far;
  far.final_displacement_ratio = 0.9;
  EXPECT_THROW(validate(quick(), far), Error);
}
