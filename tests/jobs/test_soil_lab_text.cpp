// The soil laboratory as the terminal prints it (campaign::soil_lab_text): each test's peak and
// residual, and the Mohr-Coulomb c and phi from the peaks beside those from the residuals. The
// results are made up (no DEM is run), so the figures are known.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "furrow/campaign/soil_lab.hpp"
#include "furrow/simlink/soil_test.hpp"

using namespace furrow;

namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
double sigma1_failure(double s3, double c, double phi_deg) {
  const double n = std::pow(std::tan((45 + phi_deg / 2) * kDeg), 2);
  return s3 * n + 2 * c * std::sqrt(n);
}
std::string line_with(const std::string& text, const std::string& start) {
  const auto at = text.find(start);
  if (at == std::string::npos) return "";
  return text.substr(at, text.find('\n', at) - at);
}
}  // namespace

TEST(SoilLabText, PrintsPeakAndResidualEnvelopesSideBySide) {
  simlink::TriaxialResult r;
  r.preset = "made up";
  for (const double s3 : {50.0, 100.0, 150.0}) {
    simlink::TriaxialCurve k;
    k.confining_kpa = s3;
    k.peak_deviator_kpa = sigma1_failure(s3, 20, 35) - s3;
    k.residual_deviator_kpa = sigma1_failure(s3, 2, 31) - s3;
    k.residual_after_peak = true;
    r.tests.push_back(k);
  }
  r.mohr_coulomb = simlink::peak_envelope(r.tests);
  r.mohr_coulomb_residual = simlink::residual_envelope(r.tests);
  const auto text = campaign::soil_lab_text(r.to_json());
  EXPECT_NE(text.find("Mohr-Coulomb           c / kPa   phi / deg"), std::string::npos) << text;
  char want[128];
  std::snprintf(want, sizeof want, "  from the peaks    %9.2f %11.2f", 20.0, 35.0);
  EXPECT_EQ(line_with(text, "  from the peaks").substr(0, std::string(want).size()), want) << text;
  std::snprintf(want, sizeof want, "  from the residual %9.2f %11.2f", 2.0, 31.0);
  EXPECT_EQ(line_with(text, "  from the residual").substr(0, std::string(want).size()), want) << text;
  // Each test's line carries its residual.
  std::snprintf(want, sizeof want, "residual %7.1f kPa", r.tests[1].residual_deviator_kpa);
  EXPECT_NE(line_with(text, "   100.0 kPa: peak q").find(want), std::string::npos) << text;

  EXPECT_EQ(text.find("peak in that last tenth"), std::string::npos);
  // A test that peaks at the end of loading: its residual is not a plateau, and the text says so.
  auto late = r;
  late.tests[2].residual_after_peak = false;
  EXPECT_NE(campaign::soil_lab_text(late.to_json()).find("1 of 3 tests peak in that last tenth: their residual is the end of a "
                                                         "curve still rising"),
            std::string::npos);
  // A summary written before the residual fit: the peaks alone, and it says so.
  auto older = r.to_json();
  older.erase("mohr_coulomb_residual");
  EXPECT_NE(campaign::soil_lab_text(older).find("from the residual   (not in this summary)"), std::string::npos);
  // One confining pressure: no fit of either kind.
  r.tests.resize(1);
  r.mohr_coulomb = simlink::peak_envelope(r.tests);
  r.mohr_coulomb_residual = simlink::residual_envelope(r.tests);
  const auto one = campaign::soil_lab_text(r.to_json());
  EXPECT_NE(one.find("one confining pressure: no Mohr-Coulomb fit"), std::string::npos) << one;
  EXPECT_EQ(one.find("from the residual"), std::string::npos);

  // The shear box the same way.
  simlink::ShearResult b;
  b.preset = "made up";
  for (const double sn : {25.0, 100.0}) {
    simlink::ShearCurve k;
    k.normal_kpa = sn;
    k.peak_shear_kpa = 40 + sn * std::tan(36 * kDeg);
    k.residual_shear_kpa = 1.5 + sn * std::tan(28 * kDeg);
    k.residual_after_peak = true;
    b.tests.push_back(k);
  }
  b.mohr_coulomb = simlink::peak_envelope(b.tests);
  b.mohr_coulomb_residual = simlink::residual_envelope(b.tests);
  const auto shear = campaign::soil_lab_text(b.to_json());
  std::snprintf(want, sizeof want, "  from the residual %9.2f %11.2f", 1.5, 28.0);
  EXPECT_EQ(line_with(shear, "  from the residual").substr(0, std::string(want).size()), want) << shear;
  EXPECT_NE(shear.find("last tenth of the displacement"), std::string::npos);
}
