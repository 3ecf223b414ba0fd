#pragma once
// Where a draft curve stops rising and starts fluctuating about a steady value.
// MSER-5 (White 1997): batch the series in means of 5, and truncate the warm-up at the batch
// d that minimises the standard error of the mean of what remains, searched over the first
// half of the series.
#include <cstddef>
#include <span>

namespace furrow::decoder {

struct SteadyState {
  std::size_t start_index = 0;  // first sample of the steady part
  std::size_t count = 0;        // samples in the steady part
  double mean = 0, stddev = 0, min = 0, max = 0;
  double peak_to_peak() const { return max - min; }
};

SteadyState mser5(std::span<const double> values);
// Statistics of values[first, last).
SteadyState window_stats(std::span<const double> values, std::size_t first, std::size_t last);

}  // namespace furrow::decoder
