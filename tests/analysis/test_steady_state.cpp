#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "furrow/analysis/steady_state.hpp"

using namespace furrow::analysis;

TEST(SteadyState, Mser5FindsTheEndOfARamp) {
  // 0 for 200 samples, a ramp over 100, then 1000 +/- noise for 2700: the truncation must
  // land at or just after the ramp's end (within 10 batches), not inside the ramp.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 50);
  std::vector<double> v;
  for (int i = 0; i < 200; ++i) v.push_back(0);
  for (int i = 0; i < 100; ++i) v.push_back(10.0 * i);
  for (int i = 0; i < 2700; ++i) v.push_back(1000 + noise(rng));
  const auto s = mser5(v);
  EXPECT_GE(s.start_index, 295u);
  EXPECT_LE(s.start_index, 350u);
  EXPECT_NEAR(s.mean, 1000, 5);  // 50/sqrt(2700) ~ 1: 5 is five standard errors
  EXPECT_NEAR(s.stddev, 50, 5);
}

// A noisy rise (a tool entering the soil) then a level: from a known floor the window cannot
// start before it, its figures are the window's own, and no floor or one too near the end
// gives the whole series' answer.
TEST(SteadyState, Mser5FromAFloorNeverStartsBeforeIt) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 300);
  std::vector<double> v;
  for (int i = 0; i < 400; ++i) v.push_back(600 + 2.0 * i + noise(rng));  // the tool entering
  for (int i = 0; i < 900; ++i) v.push_back(1400 + noise(rng));
  const auto whole = mser5(v), floored = mser5_from(v, 400);
  EXPECT_GE(floored.start_index, 400u);
  EXPECT_EQ(floored.count, v.size() - floored.start_index);
  EXPECT_NEAR(floored.mean, 1400, 60);  // 300 / sqrt(900) = 10 per sample; 60 allows correlation-free 6 SE
  // Its figures are the window's own: the same as window_stats over [start, end).
  const auto again = window_stats(v, floored.start_index, v.size());
  EXPECT_DOUBLE_EQ(floored.mean, again.mean);
  EXPECT_DOUBLE_EQ(floored.trend_share, again.trend_share);
  // No floor, or too little left after it: the whole series' window.
  EXPECT_EQ(mser5_from(v, 0).start_index, whole.start_index);
  EXPECT_EQ(mser5_from(v, v.size() - kMinTail + 1).start_index, whole.start_index);
  EXPECT_EQ(mser5_from(v, v.size() + 5).start_index, whole.start_index);
}

TEST(SteadyState, StationarySeriesKeepsEverything) {
  std::vector<double> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(0.3 * double(i));
  const auto s = mser5(v);
  EXPECT_LT(s.start_index, 50u);
}

TEST(SteadyState, WindowStats) {
  const std::vector<double> v = {1, 2, 3, 4, 5};
  const auto s = window_stats(v, 1, 4);
  EXPECT_EQ(s.count, 3u);
  EXPECT_DOUBLE_EQ(s.mean, 3);
  EXPECT_DOUBLE_EQ(s.peak_to_peak(), 2);
  EXPECT_DOUBLE_EQ(s.stddev, 1);
}

// The window's straight-line trend, against closed forms (the sums are exact in doubles for
// these small integers, so 1e-9 leaves only rounding).
TEST(SteadyState, AStraightLineIsAllTrend) {
  std::vector<double> v;
  for (int i = 0; i < 101; ++i) v.push_back(250.0 + 7.5 * i);
  const auto s = window_stats(v, 0, v.size());
  EXPECT_NEAR(s.trend, 7.5 * 100, 1e-9);  // the rise from the first sample to the last
  EXPECT_NEAR(s.trend_share, 1.0, 1e-12);
  EXPECT_FALSE(s.levels_off());
  // MSER-5 on a line cuts to its last half, which is still a line.
  EXPECT_FALSE(mser5(v).levels_off());
}

TEST(SteadyState, AnAlternationAboutALevelHasAlmostNoTrend) {
  // v = c (-1)^i over n even: mean 0, sum of squares n c^2, covariance with the index -c n / 2,
  // so the fitted rise is -6 c / (n + 1) and its share of the variance 3 / (n^2 - 1).
  const double c = 40;
  const std::size_t n = 100;
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = 1000 + (i % 2 ? -c : c);
  const auto s = window_stats(v, 0, n);
  EXPECT_NEAR(s.trend, -6 * c / double(n + 1), 1e-9);
  EXPECT_NEAR(s.trend_share, 3.0 / double(n * n - 1), 1e-12);
  EXPECT_TRUE(s.levels_off());
  const std::vector<double> flat(10, 3.0);
  EXPECT_EQ(window_stats(flat, 0, flat.size()).trend, 0.0);
  EXPECT_EQ(window_stats(flat, 0, flat.size()).trend_share, 0.0);
  EXPECT_TRUE(window_stats(flat, 0, flat.size()).levels_off());
}

TEST(SteadyState, ARiseUnderNoiseIsToldFromALevel) {
  // The same noise (sd 50) on a level and on a rise of 400 across the window: a straight rise
  // of R has variance R^2 / 12 (uniform), so its share here is about 13 333 / (13 333 + 2 500)
  // = 0.84; on the level the fitted line explains only chance, about 1 / n.
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 50);
  const std::size_t n = 2000;
  std::vector<double> level(n), rise(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double e = noise(rng);
    level[i] = 1000 + e;
    rise[i] = 1000 + 400.0 * double(i) / double(n - 1) + e;
  }
  const auto a = window_stats(level, 0, n), b = window_stats(rise, 0, n);
  EXPECT_TRUE(a.levels_off());
  EXPECT_LT(a.trend_share, 0.01);
  EXPECT_FALSE(b.levels_off());
  EXPECT_NEAR(b.trend_share, 0.84, 0.03);  // the sample's noise variance moves it by ~0.005
  EXPECT_NEAR(b.trend, 400, 15);           // four standard errors (50 / sqrt(n^3 / 12) x span = 3.9)
}

TEST(SteadyState, WindowInTimeTakesTheSamplesBetweenItsEnds) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, v = {9, 9, 9, 1, 2, 3, 4, 9, 9, 9};
  const auto s = window_stats_in_time(t, v, 2.5, 6.0);  // t = 3, 4, 5, 6 (both ends inclusive)
  EXPECT_EQ(s.start_index, 3u);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.trend, 3.0, 1e-12);
  EXPECT_EQ(window_stats_in_time(t, v, 7).count, 3u);  // to the end by default
  EXPECT_EQ(window_stats_in_time(t, v, 6.5, 6.7).count, 0u);
  EXPECT_EQ(window_stats_in_time(t, v, 8, 2).count, 0u);  // an inverted window is empty
}
