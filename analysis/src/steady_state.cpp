#include "furrow/analysis/steady_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace furrow::analysis {

SteadyState window_stats(std::span<const double> v, std::size_t first, std::size_t last) {
  SteadyState s;
  last = std::min(last, v.size());
  first = std::min(first, last);
  s.start_index = first;
  s.count = last - first;
  if (s.count == 0) return s;
  double sum = 0;
  s.min = std::numeric_limits<double>::infinity();
  s.max = -s.min;
  for (std::size_t i = first; i < last; ++i) {
    sum += v[i];
    s.min = std::min(s.min, v[i]);
    s.max = std::max(s.max, v[i]);
  }
  s.mean = sum / static_cast<double>(s.count);
  // Deviations from the mean, and their covariance with the index about its own mean (n-1)/2.
  const double n = static_cast<double>(s.count), xm = 0.5 * (n - 1);
  double ss = 0, sxy = 0;
  for (std::size_t i = first; i < last; ++i) {
    const double dv = v[i] - s.mean;
    ss += dv * dv;
    sxy += (static_cast<double>(i - first) - xm) * dv;
  }
  s.stddev = s.count > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  if (s.count > 1) {
    const double sxx = n * (n * n - 1) / 12;  // sum of (x - xm)^2 over x = 0 .. n-1
    s.trend = sxy / sxx * (n - 1);
    s.trend_share = ss > 0 ? std::min(1.0, sxy * sxy / (sxx * ss)) : 0.0;
  }
  return s;
}

SteadyState window_stats_in_time(std::span<const double> t, std::span<const double> v, double t0, double t1) {
  const auto n = std::min(t.size(), v.size());
  const auto first = std::size_t(std::lower_bound(t.begin(), t.begin() + n, t0) - t.begin());
  const auto last = std::size_t(std::upper_bound(t.begin(), t.begin() + n, t1) - t.begin());
  return window_stats(v, first, std::max(first, last));
}

std::size_t mser5_start(std::span<const double> means) {
  constexpr std::size_t b = 5;
  const std::size_t nb = means.size();
  if (nb < 4) return 0;
  // Suffix sums let every truncation point be scored in O(1).
  std::vector<double> suf(nb + 1, 0.0), suf2(nb + 1, 0.0);
  for (std::size_t k = nb; k-- > 0;) {
    suf[k] = suf[k + 1] + means[k];
    suf2[k] = suf2[k + 1] + means[k] * means[k];
  }
  std::size_t best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (std::size_t d = 0; d <= nb / 2; ++d) {
    const double m = static_cast<double>(nb - d);
    const double mean = suf[d] / m;
    const double ss = std::max(0.0, suf2[d] - m * mean * mean);
    const double score = ss / (m * m);
    if (score < best_score) {
      best_score = score;
      best = d;
    }
  }
  return best * b;
}

MeanSd mean_and_sd(std::span<const double> v) {
  MeanSd r;
  if (v.empty()) return r;
  for (double x : v) r.mean += x;
  r.mean /= double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.sd = v.size() > 1 ? std::sqrt(ss / double(v.size() - 1)) : 0.0;
  return r;
}

double batch_means_sem(std::span<const double> v, std::size_t first, int batches) {
  if (batches < 2 || first >= v.size()) return 0;
  const std::size_t n = v.size() - first, per = n / std::size_t(batches);
  if (per < 2) return 0;
  std::vector<double> means(std::size_t(batches), 0.0);
  for (int b = 0; b < batches; ++b) {
    double s = 0;
    for (std::size_t k = 0; k < per; ++k) s += v[first + std::size_t(b) * per + k];
    means[std::size_t(b)] = s / double(per);
  }
  double m = 0;
  for (double x : means) m += x;
  m /= double(batches);
  double ss = 0;
  for (double x : means) ss += (x - m) * (x - m);
  return std::sqrt(ss / double(batches - 1)) / std::sqrt(double(batches));
}

SteadyState mser5(std::span<const double> v) {
  constexpr std::size_t b = 5;
  const std::size_t nb = v.size() / b;
  if (nb < 4) return window_stats(v, 0, v.size());
  std::vector<double> means(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    double s = 0;
    for (std::size_t i = 0; i < b; ++i) s += v[k * b + i];
    means[k] = s / b;
  }
  return window_stats(v, mser5_start(means), v.size());
}

SteadyState mser5_from(std::span<const double> v, std::size_t first) {
  if (first == 0 || first > v.size() || v.size() - first < kMinTail) return mser5(v);
  SteadyState st = mser5(v.subspan(first));
  st.start_index += first;
  return st;
}

}  // namespace furrow::analysis
