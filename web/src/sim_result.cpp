#include "furrow/web/sim_result.hpp"

#include "furrow/analysis/steady_state.hpp"
#include "furrow/store/h5.hpp"

namespace furrow::web {

SimCurve read_sim_curve(const std::filesystem::path& path, bool curve) {
  if (!std::filesystem::exists(path)) throw Error(path.string() + ": simulation result not found");
  h5::File f(path, h5::File::Mode::read_only);
  const auto root = f.root();
  SimCurve c;
  c.depth_mm = root.attr_double("depth_mm");
  c.speed_mps = root.attr_double("speed_mps");
  c.preset = root.has_attr("preset") ? root.attr_string("preset") : "";
  c.steady_start_s = root.attr_double("steady_start_s");
  c.steady_mean_n = root.attr_double("steady_mean_n");
  c.steady_std_n = root.has_attr("steady_std_n") ? root.attr_double("steady_std_n") : 0.0;
  c.peak_to_peak_n = root.has_attr("peak_to_peak_n") ? root.attr_double("peak_to_peak_n") : 0.0;
  const bool has_trend = root.has_attr("levels_off") && root.has_attr("steady_trend_share") && root.has_attr("steady_trend_n");
  if (has_trend) {
    c.levels_off = root.attr_int("levels_off") != 0;
    c.steady_trend_n = root.attr_double("steady_trend_n");
    c.steady_trend_share = root.attr_double("steady_trend_share");
  }
  if (curve || !has_trend) {
    const auto g = root.open_group("draft");
    c.time_s = g.read_doubles("time_s");
    c.draft_n = g.read_doubles("draft_n");
    if (g.exists("tool_x_m")) c.tool_x_m = g.read_doubles("tool_x_m");
    if (c.time_s.size() != c.draft_n.size())
      throw Error(path.string() + ": /draft/time_s and /draft/draft_n differ in length (" +
                  std::to_string(c.time_s.size()) + " and " + std::to_string(c.draft_n.size()) + ")");
    if (!has_trend) {
      const auto w = analysis::window_stats_in_time(c.time_s, c.draft_n, c.steady_start_s);
      c.levels_off = w.levels_off();
      c.steady_trend_n = w.trend;
      c.steady_trend_share = w.trend_share;
    }
    if (!curve) c.time_s.clear(), c.draft_n.clear(), c.tool_x_m.clear();
  }
  return c;
}

}  // namespace furrow::web
