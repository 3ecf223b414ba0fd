#pragma once
// The field side of the comparison: the depth set-points a store holds and the complete runs'
// steady means at one of them.
#include <cstdint>
#include <optional>
#include <vector>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::comparison {

// The complete runs at one depth (and speed, when asked): their steady means, each over its window.
struct FieldStats {
  int runs = 0;
  double mean = 0, sd = 0, min = 0, max = 0;
  double p2p = 0;    // mean peak-to-peak within the windows
  double speed = 0;  // the runs' mean speed set-point
  std::vector<std::int64_t> run_ids;
};

// Which runs count: the same depth (store::same_depth) and, with `speed_mps`, a speed set-point
// within `speed_tolerance_mps` of it.
struct FieldSelection {
  double depth_mm = 0;
  std::optional<double> speed_mps;
  double speed_tolerance_mps = 0.005;
};
// Null when no complete run with a steady mean is selected.
std::optional<FieldStats> field_stats(const std::vector<store::RunRow>& runs, const FieldSelection& which);
inline std::optional<FieldStats> field_stats(const std::vector<store::RunRow>& runs, double depth_mm) {
  return field_stats(runs, FieldSelection{depth_mm});
}

// The depth set-points that have runs or jobs (a soil test has no depth), ascending, one per
// same depth.
std::vector<double> study_depths(const std::vector<store::RunRow>& runs, const std::vector<jobs::Job>& jobs);
// The depth set-points with at least one complete run that has a steady mean, ascending.
std::vector<double> depths_with_runs(const std::vector<store::RunRow>& runs);

}  // namespace furrow::comparison
