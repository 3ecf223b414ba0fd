#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "furrow/decoder/steady_state.hpp"

using namespace furrow::decoder;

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
