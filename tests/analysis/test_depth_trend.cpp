// The depth trend draft = a d^n (analysis::fit_power_law) against closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "furrow/analysis/depth_trend.hpp"

using furrow::analysis::fit_power_law;

TEST(DepthTrend, ThreeDepthsOnAPowerLawGiveItsExponentAndCoefficient) {
  // a d^1.8 at 180, 220, 260 mm (d in metres): n = 1.8 and a back, no scatter.
  const std::vector<double> d{0.18, 0.22, 0.26};
  std::vector<double> draft;
  for (const double x : d) draft.push_back(60000 * std::pow(x, 1.8));
  const auto f = fit_power_law(d, draft);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->exponent, 1.8, 1e-12);
  EXPECT_NEAR(f->coefficient / 60000, 1, 1e-12);
  EXPECT_EQ(f->points, 3u);
  ASSERT_TRUE(f->exponent_se);
  EXPECT_NEAR(*f->exponent_se, 0, 1e-12);
  EXPECT_NEAR(f->at(0.22), draft[1], 1e-8);
  // Scatter off the line shows in n's standard error.
  draft[1] *= 1.05;
  const auto g = fit_power_law(d, draft);
  ASSERT_TRUE(g && g->exponent_se);
  EXPECT_GT(*g->exponent_se, 0.05);
}

TEST(DepthTrend, TwoDepthsGiveTheExactLogRatioAndNoStandardError) {
  const std::vector<double> d{180, 260}, draft{2834, 5428};
  const auto f = fit_power_law(d, draft);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->exponent, std::log(5428.0 / 2834.0) / std::log(260.0 / 180.0), 1e-12);
  EXPECT_NEAR(f->at(180), 2834, 1e-8);
  EXPECT_NEAR(f->at(260), 5428, 1e-8);
  EXPECT_EQ(f->points, 2u);
  EXPECT_FALSE(f->exponent_se);
}

TEST(DepthTrend, OneDepthGivesNoneAndUnloggableValuesAreLeftOut) {
  EXPECT_FALSE(fit_power_law(std::vector<double>{220}, std::vector<double>{4268}));
  EXPECT_FALSE(fit_power_law(std::vector<double>{}, std::vector<double>{}));
  EXPECT_FALSE(fit_power_law(std::vector<double>{220, 220}, std::vector<double>{4200, 4300}));  // one depth, repeated
  // A zero, negative or NaN draft cannot be logged: left out, so two of four depths remain.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto f = fit_power_law(std::vector<double>{180, 200, 220, 260}, std::vector<double>{2834, 0, nan, 5428});
  ASSERT_TRUE(f);
  EXPECT_EQ(f->points, 2u);
  EXPECT_NEAR(f->exponent, std::log(5428.0 / 2834.0) / std::log(260.0 / 180.0), 1e-12);
  EXPECT_FALSE(fit_power_law(std::vector<double>{180, 220}, std::vector<double>{-1, 4268}));
  EXPECT_THROW(fit_power_law(std::vector<double>{180, 220}, std::vector<double>{2834}), std::invalid_argument);
}

TEST(DepthTrend, TheDemoFieldGrowsAboutAsDToThe1Point77) {
  // The demo's field means (the figures): 2834 / 4268 / 5428 N at 180 / 220 / 260 mm.
  const auto f = fit_power_law(std::vector<double>{0.18, 0.22, 0.26}, std::vector<double>{2834, 4268, 5428});
  ASSERT_TRUE(f && f->exponent_se);
  EXPECT_NEAR(f->exponent, 1.77, 0.01);
  EXPECT_LT(*f->exponent_se, 0.2);
}
