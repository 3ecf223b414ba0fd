#pragma once
// Where a draft curve stops rising and starts fluctuating about a steady value.
// MSER-5 (White 1997): batch the series in means of 5, and truncate the warm-up at the batch
// d that minimises the standard error of the mean of what remains, searched over the first
// half of the series.
#include <cstddef>
#include <limits>
#include <span>

namespace furrow::analysis {

struct SteadyState {
  std::size_t start_index = 0;  // first sample of the steady part
  std::size_t count = 0;        // samples in the steady part
  double mean = 0, stddev = 0, min = 0, max = 0;
  // The window's least-squares straight line against the sample index (the samples are evenly
  // spaced in time): `trend` is its rise from the window's first sample to its last, in the
  // series' units; `trend_share` is the fraction of the window's variance that the line
  // explains (its R^2): 0 for a series level on average, 1 for a straight line.
  double trend = 0, trend_share = 0;
  double peak_to_peak() const { return max - min; }
  // MSER-5 always returns a window, even on a curve that never stops rising (then it cuts to
  // the rising tail). A window levels off when fluctuation, not a straight-line trend, makes
  // at least three quarters of its variance (docs/subsoiler.md, "Does the curve level off?").
  static constexpr double kLevelTrendShare = 0.25;
  bool levels_off() const { return count >= 3 && trend_share < kLevelTrendShare; }
};

SteadyState mser5(std::span<const double> values);
// MSER-5 over values[first, end) only, for a series whose first values are known not to be
// steady (a tool still entering the soil); start_index counts from the series' start. With
// fewer than kMinTail values from `first` on, the whole series (mser5).
SteadyState mser5_from(std::span<const double> values, std::size_t first);
inline constexpr std::size_t kMinTail = 20;
// Standard error of the mean of values[first, end) for a correlated series, by batch means:
// the window in `batches` equal batches, sd of their means / sqrt(batches). 0 with fewer than
// two samples per batch.
double batch_means_sem(std::span<const double> values, std::size_t first, int batches = 10);
// Mean and sample standard deviation (n - 1; 0 for fewer than two values) of a set of values,
// e.g. the repeats at a depth or the replicas of a simulation.
struct MeanSd {
  double mean = 0, sd = 0;
};
MeanSd mean_and_sd(std::span<const double> values);
// MSER-5's truncation alone, from the batch means of 5 (the part a long series can keep in
// memory a fifth of): the index of the first value of the steady part. With fewer than four
// batches, 0.
std::size_t mser5_start(std::span<const double> batch_means);
// Statistics of values[first, last).
SteadyState window_stats(std::span<const double> values, std::size_t first, std::size_t last);
// Statistics of the values whose time (ascending, one per value) is in [t0, t1].
SteadyState window_stats_in_time(std::span<const double> time, std::span<const double> values, double t0,
                                 double t1 = std::numeric_limits<double>::infinity());

}  // namespace furrow::analysis
