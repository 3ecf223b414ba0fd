#pragma once
// The simulated draft curve of a done job, read from its result HDF5 (the layout written by
// furrow::simlink::run_subsoiler: root attributes depth_mm, speed_mps, preset,
// steady_start_s, steady_mean_n, steady_std_n, peak_to_peak_n, steady_trend_n, steady_trend_share,
// levels_off; group /draft with time_s,
// tool_x_m, draft_n, ...). Read here with furrow::h5 directly, so the report depends on the
// file's layout only, not on the DEM library.
#include <filesystem>
#include <string>
#include <vector>

namespace furrow::web {

struct SimCurve {
  double depth_mm = 0, speed_mps = 0;
  std::string preset;
  double steady_start_s = 0, steady_mean_n = 0, steady_std_n = 0, peak_to_peak_n = 0;
  // Does the steady window level off (analysis::SteadyState::levels_off)? From the root
  // attributes, or, in result files older than them, from the curve itself.
  double steady_trend_n = 0, steady_trend_share = 0;
  bool levels_off = true;
  std::vector<double> time_s, tool_x_m, draft_n;  // empty when read with curve = false
};

// Throws furrow::Error naming the file and the missing object.
SimCurve read_sim_curve(const std::filesystem::path& result_h5, bool curve = true);

}  // namespace furrow::web
