#pragma once
// A sweep's grid (jobs::Sweep): each depth x speed point with its job, the simulated steady draft
// when done, the field runs there and ASABE D497 there. Its page, /api/sweeps/{id} and its CSV
// render from it (web/).
#include <cstdint>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/analysis/asabe.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::comparison {

struct SweepPoint {
  double depth_mm = 0, speed_mps = 0;
  std::optional<jobs::Job> job;  // the newest with the point's parameters
  std::optional<double> sim_mean_n;
  int field_runs = 0;
  std::optional<double> field_mean_n, field_sd_n;
  double asabe_n = 0, asabe_low_n = 0, asabe_high_n = 0;
};
struct SweepGrid {
  nlohmann::json sweep;            // jobs::Sweep::to_json()
  std::vector<SweepPoint> points;  // depth by depth, each speed in turn
  int done = 0;
};
// Field runs fall on a point at its depth (store::same_depth) and within this of its speed.
inline constexpr double kSweepSpeedToleranceMps = 0.05;
// Throws NotFound for an unknown sweep.
SweepGrid sweep_grid(store::RunStore& st, std::int64_t sweep_id, const analysis::AsabeD497& asabe);

}  // namespace furrow::comparison
