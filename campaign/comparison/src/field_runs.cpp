#include "furrow/comparison/field_runs.hpp"

#include <algorithm>
#include <cmath>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/store/depth_setpoint.hpp"

namespace furrow::comparison {

namespace {
bool counts(const store::RunRow& r) { return r.state == store::RunState::complete && r.summary.mean_draft_n.has_value(); }

// Sorted, values at the same depth as the one before dropped.
std::vector<double> distinct_depths(std::vector<double> all) {
  std::sort(all.begin(), all.end());
  std::vector<double> out;
  for (double d : all)
    if (out.empty() || !store::same_depth(out.back(), d)) out.push_back(d);
  return out;
}
}  // namespace

std::optional<FieldStats> field_stats(const std::vector<store::RunRow>& runs, const FieldSelection& which) {
  FieldStats f;
  std::vector<double> means, p2p;
  double speed = 0;
  for (const auto& r : runs) {
    if (!counts(r) || !store::same_depth(r.info.depth_setpoint_mm, which.depth_mm)) continue;
    if (which.speed_mps && std::abs(r.info.speed_setpoint_mps - *which.speed_mps) > which.speed_tolerance_mps) continue;
    means.push_back(*r.summary.mean_draft_n);
    if (r.summary.draft_peak_to_peak_n) p2p.push_back(*r.summary.draft_peak_to_peak_n);
    speed += r.info.speed_setpoint_mps;
    f.run_ids.push_back(r.id);
  }
  if (means.empty()) return std::nullopt;
  f.runs = static_cast<int>(means.size());
  const auto ms = analysis::mean_and_sd(means);
  f.mean = ms.mean;
  f.sd = ms.sd;
  f.min = *std::min_element(means.begin(), means.end());
  f.max = *std::max_element(means.begin(), means.end());
  double ps = 0;
  for (double v : p2p) ps += v;
  f.p2p = p2p.empty() ? 0.0 : ps / double(p2p.size());
  f.speed = speed / double(means.size());
  return f;
}

std::vector<double> study_depths(const std::vector<store::RunRow>& runs, const std::vector<jobs::Job>& jobs) {
  std::vector<double> all;
  for (const auto& r : runs) all.push_back(r.info.depth_setpoint_mm);
  for (const auto& j : jobs)
    if (!j.params.is_soil_test()) all.push_back(j.params.depth_setpoint_mm);  // a soil test has no depth
  return distinct_depths(std::move(all));
}

std::vector<double> depths_with_runs(const std::vector<store::RunRow>& runs) {
  std::vector<double> all;
  for (const auto& r : runs)
    if (counts(r)) all.push_back(r.info.depth_setpoint_mm);
  return distinct_depths(std::move(all));
}

}  // namespace furrow::comparison
