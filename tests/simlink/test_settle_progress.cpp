// The bed build's progress within a settle (settle_progress): it must move while the force
// ratio falls even when the steps are a small share of the step limit, never go back, and be
// 1 exactly when the criterion is met.
#include <gtest/gtest.h>

#include "furrow/simlink/subsoiler.hpp"

namespace furrow::simlink {
namespace {

TEST(SettleProgress, FollowsTheForceRatioOnALogScale) {
  // From 1 to the limit 0.01: 0.1 is half way on a log scale, though only 1 % of the steps.
  EXPECT_NEAR(settle_progress(1.0, 0.1, 0.01, 4000, 400000), 0.5, 1e-12);
  EXPECT_NEAR(settle_progress(1.0, 0.01 * 1.0000001, 0.01, 4000, 400000), 1.0, 1e-6);
  EXPECT_EQ(settle_progress(1.0, 0.009, 0.01, 4000, 400000), 1.0);
  // The steps' share when it is the larger (a ratio that does not fall).
  EXPECT_NEAR(settle_progress(1.0, 1.0, 0.01, 200000, 400000), 0.5, 1e-12);
}

TEST(SettleProgress, NeverGoesBackWhenTheRatioRisesAgain) {
  double shown = 0;
  shown = settle_progress(1.0, 0.1, 0.01, 1000, 400000, shown);
  const double before = shown;
  shown = settle_progress(1.0, 0.5, 0.01, 1500, 400000, shown);  // a burst: the ratio rises
  EXPECT_EQ(shown, before);
  shown = settle_progress(1.0, 0.05, 0.01, 2000, 400000, shown);
  EXPECT_GT(shown, before);
  EXPECT_LE(shown, 1.0);
}

TEST(SettleProgress, AStartBelowTheLimitIsDone) {
  EXPECT_EQ(settle_progress(0.005, 0.005, 0.01, 500, 400000), 1.0);
}

}  // namespace
}  // namespace furrow::simlink
