// The report's short texts: the signed relative error as the pages print it, and a calibrated
// soil model's readable label.
#include <gtest/gtest.h>

#include "furrow/comparison/study_summary.hpp"
#include "furrow/web/report_text.hpp"
#include "web/fixtures.hpp"

using namespace furrow;

TEST(ReportText, SignedPercentCarriesItsSign) {
  EXPECT_EQ(web::signed_pct(21.68), "+21.7 %");
  EXPECT_EQ(web::signed_pct(-4.49), "\u22124.5 %");  // a minus sign, not a hyphen
  EXPECT_EQ(web::signed_pct(-10.7553, 2), "\u221210.76 %");
  EXPECT_EQ(web::signed_pct(0.3, 0), "0 %");  // rounds to zero: no sign
  EXPECT_EQ(web::signed_pct(-0.04), "0.0 %");
  EXPECT_EQ(web::signed_pct(NAN), "n/a");
}

TEST(ReportText, SignedErrorIsSimulatedMinusFieldOverField) {
  // The demo's 260 mm row: the simulation below the field is negative.
  EXPECT_NEAR(*comparison::signed_error_pct(5428, 4844), -10.7590, 1e-3);
  EXPECT_NEAR(*comparison::signed_error_pct(2834, 3670), 29.4989, 1e-3);
  EXPECT_FALSE(comparison::signed_error_pct(0, 100).has_value());
}

TEST(ReportText, PressureInTheUnitThatFits) {
  EXPECT_EQ(web::pressure_text(1.255e5), "126 kPa");  // 125.5 rounds half away from zero
  EXPECT_EQ(web::pressure_text(6.137e5), "614 kPa");
  EXPECT_EQ(web::pressure_text(61400), "61.4 kPa");
  EXPECT_EQ(web::pressure_text(3000), "3.00 kPa");
  EXPECT_EQ(web::pressure_text(999700), "1.00 MPa");
  EXPECT_EQ(web::pressure_text(1.5e6), "1.50 MPa");
  EXPECT_EQ(web::pressure_text(850), "850 Pa");
  EXPECT_EQ(web::pressure_text(0), "0 Pa");
}

TEST(ReportText, SoilModelLabelNamesBaseLawStrengthAndTrainingDepth) {
  auto m = furrow::testing::make_soil_model(220, 4268, {1, 2});
  EXPECT_EQ(web::soil_model_label(m), "quick, cemented 210 kPa, fitted at 220 mm");
  // The demo's model: the cohesive law, its contact cohesion the unknown.
  m.name = "quick-cohesive-1.255e+05-e704cc88";
  m.strength_pa = 1.255e5;
  m.calibration["soil_law"] = "cohesive";
  EXPECT_EQ(web::soil_model_label(m), "quick, cohesive 126 kPa, fitted at 220 mm");
  m.depth_setpoint_mm = 220.5;
  m.base_preset = "paper";
  EXPECT_EQ(web::soil_model_label(m), "paper, cohesive 126 kPa, fitted at 220.5 mm");
  EXPECT_EQ(web::soil_model_label(m).find(m.name), std::string::npos);  // the hash is a detail, not the label
}
