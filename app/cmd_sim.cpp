// `furrow sim --depth-mm D --speed-mps V --preset NAME [--tool FILE] [--out FILE.h5] [--json]`:
// one pass of the subsoiler through the preset's bonded bed; `--enqueue --db FILE` queues it
// for a worker instead. `furrow tool export --out tool.stl [--svg FILE]` writes the tool.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/common/progress.hpp"
#include "furrow/common/json_file.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::app {

namespace {

// --tool: an STL (the working point is its lowest vertex, units from --tool-scale) or a tool
// JSON ({"stl": ...} or {"subsoiler": {...}}, docs/subsoiler.md).
simlink::ToolSpec tool_from_file(const std::string& file, double scale, double yaw_deg) {
  const std::filesystem::path p = file;
  if (p.extension() == ".json")
    return simlink::ToolSpec::from_json(read_json_file(p), p.string(), p.parent_path());
  simlink::ToolSpec t;
  t.stl = p;
  t.stl_scale = scale;
  t.stl_yaw_deg = yaw_deg;
  t.placed_triangles();  // parse now: a bad STL fails before any bed is built
  return t;
}

// The pass's numerical options over the preset's: resting regions, the active window, the
// stopping rule (docs/subsoiler.md).
struct PassOptions {
  std::string resting, window, stop;
  double rest_distance = 0, rest_time = 0, rest_wake = -1;
  double window_reach = 0, window_ahead = -1, stop_sem = 0;

  void add_to(CLI::App* cmd) {
    cmd->add_option("--resting", resting, "resting regions on or off (default: the preset's)")->check(CLI::IsMember({"on", "off"}));
    cmd->add_option("--rest-distance-m", rest_distance, "resting regions: the rest distance (default: the preset's, else 1e-4)");
    cmd->add_option("--rest-time-s", rest_time, "resting regions: how long quiet before rest (default: the preset's, else 0.01)");
    cmd->add_option("--rest-wake-distance-m", rest_wake,
                    "resting regions: a neighbour this far from its anchor wakes (default: a quarter of the rest distance)");
    cmd->add_option("--window", window, "the active window (only the soil near the tool integrated) on or off (default: the preset's)")
        ->check(CLI::IsMember({"on", "off"}));
    cmd->add_option("--window-reach-m", window_reach,
                    "active window: how far from the tool's surface spheres move (default: the preset's, else 0.12)");
    cmd->add_option("--window-ahead-m", window_ahead,
                    "active window: how much farther ahead of the tool the soil moves (default: the preset's, else 0)");
    cmd->add_option("--stop", stop, "end the pass when its steady mean is known (on) or after the whole travel (off) (default: the preset's)")
        ->check(CLI::IsMember({"on", "off"}));
    cmd->add_option("--stop-sem", stop_sem,
                    "stopping rule: the standard error to reach, as a share of the mean (default: the preset's, else 0.02)");
  }
  bool any() const {
    return !resting.empty() || rest_distance != 0 || rest_time != 0 || rest_wake != -1 || !window.empty() ||
           window_reach != 0 || window_ahead != -1 || !stop.empty() || stop_sem != 0;
  }
  void apply(simlink::SimPreset& p) const {
    if (!resting.empty()) p.resting.enabled = resting == "on";
    if (rest_distance != 0) {
      if (!(rest_distance > 0)) throw Error("--rest-distance-m: must be > 0");
      p.resting.distance_m = rest_distance;
    }
    if (rest_time != 0) {
      if (!(rest_time > 0 && rest_time <= 1)) throw Error("--rest-time-s: must be in (0, 1]");
      p.resting.time_s = rest_time;
    }
    if (rest_wake != -1) {
      if (!(rest_wake >= 0 && rest_wake <= p.resting.distance_m))
        throw Error("--rest-wake-distance-m: must be in [0, the rest distance]");
      p.resting.wake_distance_m = rest_wake;
    }
    if (!window.empty()) p.active_window.enabled = window == "on";
    if (window_reach != 0) {
      if (!(window_reach > 0 && window_reach <= 2 && 4 * p.active_window.update_m <= window_reach))
        throw Error("--window-reach-m: must be in (0, 2] m and at least 4 x the window's update_m");
      p.active_window.reach_m = window_reach;
    }
    if (window_ahead != -1) {
      if (!(window_ahead >= 0 && window_ahead <= 5)) throw Error("--window-ahead-m: must be in [0, 5] m");
      p.active_window.ahead_m = window_ahead;
    }
    if (!stop.empty()) p.stop_rule.enabled = stop == "on";
    if (stop_sem != 0) {
      if (!(stop_sem > 0 && stop_sem < 1)) throw Error("--stop-sem: must be in (0, 1): a share of the mean");
      p.stop_rule.relative_sem = stop_sem;
    }
    if (p.active_window.enabled && p.resting.enabled)
      throw Error("--window on: not with resting regions on (both hold spheres; choose one)");
  }
};

}  // namespace

void register_sim(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim", "Simulate the subsoiler at one depth and speed (DEM)");
  struct Args {
    double depth_mm = 0, speed_mps = 1.0, tool_scale = 1.0, tool_yaw = 0;
    std::string preset = "quick", tool, out, bed_cache, db = "furrow.db";
    int threads = 0;
    bool json = false, enqueue = false, no_progress = false;
    PassOptions pass;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--depth-mm", a->depth_mm, "working depth of the point below the surface, mm")->required();
  cmd->add_option("--speed-mps", a->speed_mps, "travel speed, m/s")->capture_default_str();
  cmd->add_option("--preset", a->preset, "paper, quick, test, or a preset JSON file")->capture_default_str();
  cmd->add_option("--tool", a->tool, "an STL of the tool, or a tool JSON (default: the preset's subsoiler)");
  cmd->add_option("--tool-scale", a->tool_scale, "STL units to metres (0.001 for mm)")->capture_default_str();
  cmd->add_option("--tool-yaw-deg", a->tool_yaw, "rotate the STL about z so its travel is +x");
  cmd->add_option("--out", a->out, "result HDF5 (default sim-<depth>mm-<preset>.h5)");
  cmd->add_option("--bed-cache", a->bed_cache, "where settled beds are cached (default $FURROW_BED_CACHE or ~/.cache/furrow/beds)");
  cmd->add_option("--threads", a->threads, "OpenMP threads (default: all cores)");
  a->pass.add_to(cmd);
  cmd->add_flag("--json", a->json, "print the summary as JSON");
  cmd->add_flag("--no-progress", a->no_progress, "no progress bar");
  cmd->add_flag("--enqueue", a->enqueue, "queue the simulation in --db for a worker instead of running it");
  cmd->add_option("--db", a->db, "SQLite database for --enqueue")->capture_default_str();
  cmd->callback([a] {
    if (!(a->depth_mm > 0)) throw Error("--depth-mm: must be > 0");
    if (!(a->speed_mps > 0)) throw Error("--speed-mps: must be > 0");
    if (a->threads < 0) throw Error("--threads: must be >= 1");
    simlink::SimRequest rq;
    rq.preset = simlink::SimPreset::load(a->preset);
    if (!a->tool.empty()) rq.preset.tool = tool_from_file(a->tool, a->tool_scale, a->tool_yaw);
    a->pass.apply(rq.preset);
    if (a->enqueue && a->pass.any())
      throw Error("--resting, --rest-*, --window, --window-*, --stop, --stop-sem: not with --enqueue (put \"resting\", "
                  "\"active_window\" or \"stop_rule\" in a preset file)");
    if (a->enqueue) {
      store::RunStore st(a->db);
      jobs::JobQueue q(st.db());
      jobs::SimParams p;
      p.depth_setpoint_mm = a->depth_mm;
      p.speed_setpoint_mps = a->speed_mps;
      // Paths are stored absolute: the worker runs elsewhere.
      const bool preset_is_file = a->preset.find('/') != std::string::npos ||
                                  std::filesystem::path(a->preset).extension() == ".json";
      p.preset = preset_is_file ? std::filesystem::absolute(a->preset).string() : a->preset;
      if (!a->tool.empty()) {
        p.tool = std::filesystem::absolute(a->tool).string();
        if (std::filesystem::path(a->tool).extension() != ".json" && (a->tool_scale != 1.0 || a->tool_yaw != 0))
          p.overrides = {{"tool", {{"stl_scale", a->tool_scale}, {"stl_yaw_deg", a->tool_yaw}}}};
      }
      const auto [id, fresh] = q.enqueue(p);
      if (a->json)
        std::printf("%s\n", nlohmann::json{{"job", id}, {"new", fresh}}.dump().c_str());
      else
        std::printf("job %lld %s\n", static_cast<long long>(id), fresh ? "queued" : "already exists (same parameters)");
      return;
    }
    rq.depth_mm = a->depth_mm;
    rq.speed_mps = a->speed_mps;
    rq.out = a->out.empty() ? "sim-" + std::to_string(int(a->depth_mm)) + "mm-" + rq.preset.name + ".h5" : a->out;
    if (!a->bed_cache.empty()) rq.bed_cache_dir = a->bed_cache;
    rq.threads = a->threads;
    rq.progress_bar = !a->no_progress;
    if (rq.progress_bar) {
      // The bed build (the first 30 % of a pass's progress when the bed is not cached) gets a
      // bar of its own with an ETA; its stages move within themselves (settle_progress).
      auto last = std::make_shared<std::string>();
      auto bar = std::make_shared<std::unique_ptr<ProgressBar>>();
      rq.progress = [last, bar](double f, const std::string& stage) {
        if (stage.rfind("bed:", 0) == 0) {
          if (stage != *last) {
            if (!*bar) std::fprintf(stderr, "building the soil bed (once; cached for the next passes)\n");
            *last = stage;
          }
          if (!*bar) *bar = std::make_unique<ProgressBar>("soil bed", 1.0);
          (*bar)->update(std::clamp(f / 0.3, 0.0, 1.0));
        } else if (*bar) {
          (*bar)->finish();
          bar->reset();
        }
      };
    }
    const auto s = simlink::run_subsoiler(rq);
    if (a->json) {
      std::printf("%s\n", s.to_json().dump(2).c_str());
    } else {
      if (s.levels_off)
        std::printf("depth %.0f mm, %.2f m/s, preset %s: steady draft %.0f N (sd %.0f N, range %.0f N) from %.3f s; %zu samples -> %s\n",
                    s.depth_mm, s.speed_mps, s.preset.c_str(), s.steady_mean_n, s.steady_std_n, s.peak_to_peak_n,
                    s.steady_start_s, s.samples, rq.out.c_str());
      else
        std::printf("depth %.0f mm, %.2f m/s, preset %s: the draft does not level off (it rises %.0f N over the window from "
                    "%.3f s, %.0f %% of the window's variance); mean of that window %.0f N; %zu samples -> %s\n",
                    s.depth_mm, s.speed_mps, s.preset.c_str(), s.steady_trend_n, s.steady_start_s, 100 * s.steady_trend_share,
                    s.steady_mean_n, s.samples, rq.out.c_str());
      // The mean is the tool's own draft only where the whole tool is in the soil
      // (docs/subsoiler.md, "Stopping when the mean is known"); say so when it is not.
      const double window_from_m = s.steady_start_s * s.speed_mps;
      if (s.travel_done_m < s.engaged_travel_m)
        std::printf("  the pass ended at %.2f m of travel, before the whole tool was in the soil (from %.2f m): "
                    "its draft is of a tool still entering; give a longer travel_m\n",
                    s.travel_done_m, s.engaged_travel_m);
      else if (window_from_m < s.engaged_travel_m)
        std::printf("  the window starts at %.2f m of travel, before the whole tool is in the soil (from %.2f m): "
                    "its mean includes the tool's entry\n",
                    window_from_m, s.engaged_travel_m);
    }
  });
}

void register_tool(CLI::App& app) {
  auto* cmd = app.add_subcommand("tool", "The simulated tool's geometry");
  cmd->require_subcommand(1);
  auto* ex = cmd->add_subcommand("export", "write the tool as binary STL (and a drawing as SVG)");
  struct Args {
    std::string out, svg, preset = "paper", spec;
  };
  auto a = std::make_shared<Args>();
  ex->add_option("--out", a->out, "STL file")->required();
  ex->add_option("--svg", a->svg, "also write a side and front drawing as SVG");
  ex->add_option("--preset", a->preset, "take the tool from this preset")->capture_default_str();
  ex->add_option("--spec", a->spec, "a tool JSON instead ({\"subsoiler\": {...}} or {\"stl\": ...})");
  ex->callback([a] {
    simlink::ToolSpec t = a->spec.empty() ? simlink::SimPreset::load(a->preset).tool
                                          : simlink::ToolSpec::from_json(read_json_file(a->spec), a->spec,
                                                                         std::filesystem::path(a->spec).parent_path());
    const auto tris = t.placed_triangles();
    simlink::write_stl_binary(a->out, tris);
    if (!a->svg.empty()) {
      std::ofstream f(a->svg);
      f << simlink::tool_svg(tris);
      if (!f) throw Error(a->svg + ": cannot write");
    }
    std::printf("%zu triangles -> %s%s%s\n", tris.size(), a->out.c_str(), a->svg.empty() ? "" : ", ", a->svg.c_str());
  });
}

}  // namespace furrow::app
