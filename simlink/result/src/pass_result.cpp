#include "furrow/sim_result/pass_result.hpp"

#include <unistd.h>

#include <algorithm>
#include <type_traits>

#include "furrow/analysis/steady_state.hpp"
#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"
#include "furrow/h5/h5.hpp"

namespace furrow::simlink {

void DraftSeries::write(const h5::Group& g) const {
  g.write("time_s", time_s);
  g.write("tool_x_m", tool_x_m);
  g.write("draft_n", draft_n);
  g.write("vertical_n", vertical_n);
  g.write("lateral_n", lateral_n);
  g.write("bonds_broken", bonds_broken);
  g.write("far_wall_n", far_wall_n);
  g.write("bin_drag_n", bin_drag_n);
  g.set_units({{"time_s", "s"}, {"tool_x_m", "m"}, {"draft_n", "N"}, {"vertical_n", "N"}, {"lateral_n", "N"},
               {"bonds_broken", "1"}, {"far_wall_n", "N"}, {"bin_drag_n", "N"}});
}

DraftSeries DraftSeries::read(const h5::Group& g) {
  DraftSeries s;
  s.time_s = g.read_doubles("time_s");
  s.tool_x_m = g.read_doubles("tool_x_m");
  s.draft_n = g.read_doubles("draft_n");
  s.vertical_n = g.read_doubles("vertical_n");
  s.lateral_n = g.read_doubles("lateral_n");
  s.bonds_broken = g.read_int64("bonds_broken");
  if (g.exists("far_wall_n")) s.far_wall_n = g.read_doubles("far_wall_n");
  if (g.exists("bin_drag_n")) s.bin_drag_n = g.read_doubles("bin_drag_n");
  if (s.time_s.size() != s.draft_n.size())
    throw Error(g.where() + ": time_s and draft_n differ in length (" + std::to_string(s.time_s.size()) + " and " +
                std::to_string(s.draft_n.size()) + ")");
  return s;
}

PassSummary PassResult::summary(const std::string& where) const {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(summary_json);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": summary_json is not JSON: " + e.what());
  }
  return PassSummary::from_json(j, where + ": summary_json");
}

double PassResult::steady_from_travel_m(const std::string& where) const {
  const auto p = nlohmann::json::parse(preset_json, nullptr, false);
  if (!p.is_object() || p.value("steady_from", std::string("start")) != "engagement") return 0;
  const auto s = nlohmann::json::parse(summary_json, nullptr, false);
  if (!s.is_object() || !s.contains("engaged_travel_m") || !s["engaged_travel_m"].is_number())
    throw Error(where + ": its preset counts the steady draft from the engagement, but its summary has no engaged_travel_m");
  return s["engaged_travel_m"].get<double>();
}

void PassResult::write(const std::filesystem::path& file) const {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  const auto tmp = file.string() + ".tmp." + std::to_string(::getpid());
  {
    h5::File f(tmp, h5::File::Mode::create_truncate);
    const auto root = f.root();
    root.set_attr("format", kPassResultFormat);
    root.set_attr("depth_mm", depth_mm);
    root.set_attr("speed_mps", speed_mps);
    root.set_attr("preset", preset);
    SteadyFigures::each(*this, [&](const char* key, const auto& v) {
      if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>)
        root.set_attr(key, std::int64_t(v));
      else
        root.set_attr(key, v);
    });
    root.set_attr("time_step_s", time_step_s);
    root.set_attr("preset_json", preset_json);
    root.set_attr("summary_json", summary_json);
    DraftSeries::write(root.create_group("draft"));
    const auto tool = root.create_group("tool");
    tool.write("triangles_m", tool_triangles_m, {hsize_t(tool_triangles_m.size() / 9), 3, 3});
    tool.set_units("triangles_m", "m");
  }
  std::filesystem::rename(tmp, file);
}

PassResult PassResult::read(const std::filesystem::path& file, bool curve) {
  if (!std::filesystem::exists(file)) throw Error(file.string() + ": simulation result not found");
  h5::File f(file, h5::File::Mode::read_only);
  const auto root = f.root();
  PassResult r;
  r.depth_mm = root.attr_double("depth_mm");
  r.speed_mps = root.attr_double("speed_mps");
  r.preset = root.has_attr("preset") ? root.attr_string("preset") : "";
  // The start and the mean are in every result; the others are 0 (or from the curve) in older ones.
  std::vector<const void*> missing;
  SteadyFigures::each(r, [&](const char* key, auto& v) {
    const void* at = &v;
    const bool required = at == &r.steady_start_s || at == &r.steady_mean_n;
    if (!required && !root.has_attr(key)) {
      missing.push_back(at);
    } else if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>) {
      v = root.attr_int(key) != 0;
    } else {
      v = root.attr_double(key);
    }
  });
  const auto has = [&](const void* at) { return std::find(missing.begin(), missing.end(), at) == missing.end(); };
  r.time_step_s = root.has_attr("time_step_s") ? root.attr_double("time_step_s") : 0.0;
  r.preset_json = root.has_attr("preset_json") ? root.attr_string("preset_json") : "";
  r.summary_json = root.has_attr("summary_json") ? root.attr_string("summary_json") : "";
  const bool has_trend = has(&r.levels_off) && has(&r.steady_trend_share) && has(&r.steady_trend_n);
  if (curve || !has_trend) {
    static_cast<DraftSeries&>(r) = DraftSeries::read(root.open_group("draft"));
    if (!has_trend) {
      // Written before the trend was recorded: the same figures from the curve itself.
      const auto w = analysis::window_stats_in_time(r.time_s, r.draft_n, r.steady_start_s);
      r.levels_off = w.levels_off();
      r.steady_trend_n = w.trend;
      r.steady_trend_share = w.trend_share;
    }
    if (!curve) static_cast<DraftSeries&>(r) = DraftSeries{};
    else if (root.exists("tool")) r.tool_triangles_m = root.open_group("tool").read_doubles("triangles_m");
  }
  return r;
}

}  // namespace furrow::simlink
