#pragma once
// What a subsoiler pass tells the rest of furrow: the steady window's figures (also the result
// file's attributes), one pass's summary, and a pass job's summary over its replicas (the job
// row's summary_json, docs/api.md). The keys are spelled here and in pass_summary.cpp only; the
// pass writes these structs, the queue's runner, the daemon, the calibration and the report read
// them. Apart from the DEM, like the result file.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::analysis {
struct SteadyState;
}

namespace furrow::simlink {

// The steady window of a draft curve (analysis::SteadyState, MSER-5). The window levels off when
// the trend's share of its variance is under a quarter; when it does not, steady_mean_n is the
// mean of a curve still rising, not a steady value.
struct SteadyFigures {
  double steady_start_s = 0, steady_mean_n = 0, steady_std_n = 0, peak_to_peak_n = 0;
  double steady_trend_n = 0, steady_trend_share = 0;
  bool levels_off = false;

  // The figures of a window found on a curve of these times (the pass's rule: MSER-5 over the
  // whole curve, analysis::mser5).
  static SteadyFigures of(const analysis::SteadyState& window, const std::vector<double>& time_s);
  // The first record at which the tool has travelled `engaged_travel_m` (tool_x_m from its first
  // record): where the window may start when the preset counts the steady draft from the
  // engagement ("steady_from": "engagement"); 0 for an engagement of 0.
  static std::size_t engagement_record(const std::vector<double>& tool_x_m, double engaged_travel_m);
  // Visits (name, member) in a fixed order: the result file's attributes and the summary's keys.
  template <class Figures, class Visit>
  static void each(Figures& f, Visit&& visit) {
    visit("steady_start_s", f.steady_start_s);
    visit("steady_mean_n", f.steady_mean_n);
    visit("steady_std_n", f.steady_std_n);
    visit("peak_to_peak_n", f.peak_to_peak_n);
    visit("steady_trend_n", f.steady_trend_n);
    visit("steady_trend_share", f.steady_trend_share);
    visit("levels_off", f.levels_off);
  }
};

// One pass: what run_subsoiler gives (simlink::SimSummary adds the bed's own description).
struct PassSummary : SteadyFigures {
  double depth_mm = 0, speed_mps = 0;
  std::string preset;
  double duration_s = 0;
  std::size_t samples = 0;
  // Standard error of steady_mean_n within this pass (batch means over the window): how well
  // one pass pins its own mean, not the scatter between beds.
  double steady_sem_n = 0;
  double mean_vertical_n = 0, mean_lateral_n = 0;
  std::size_t bonds_total = 0, bonds_broken = 0;
  // Bonds broken before the tool's front reached the soil (the bin's entry wall): the bed
  // breaking under its own weight, not the tool's work. Should be 0.
  std::size_t bonds_broken_before_tool = 0;
  double rest_force_ratio = 0;  // unbalanced force / weight when the bonds were installed (0: no rest)
  nlohmann::json bed;           // the bed it ran on (simlink::BedInfo::to_json), as recorded
  double wall_time_s = 0;
  std::int64_t neighbour_rebuilds = 0;
  // Resting regions (SimPreset::resting): the mean share of the spheres at rest over the
  // recorded pass (from the resume on, for a resumed pass), and the spheres put to rest and
  // woken in it.
  double resting_share = 0;
  std::size_t rest_events = 0, wake_events = 0;
  // The active window (SimPreset::active_window): the mean share of the spheres it held (not
  // integrated) over the recorded pass, and how many times it activated and held one.
  double window_held_share = 0;
  std::size_t window_activations = 0, window_holds = 0;
  // What ended the pass: "travel" (the preset's whole travel) or "target" (the stopping rule:
  // the steady mean known to the target's standard error, SimPreset::stop_rule); and how far
  // the tool went.
  std::string ended_by = "travel";
  double travel_done_m = 0;
  // The travel from which the whole tool is in the soil (simlink::PlacedTool): the stopping
  // rule does not end a pass before it.
  double engaged_travel_m = 0;
  bool resumed = false;
  std::string file;  // its result file, when a job of several replicas records it; else empty

  nlohmann::json to_json() const;
  // Lenient, for rows written by older versions: a figure that is missing or of another type
  // keeps its default. Throws furrow::Error naming `where` when `j` is not an object with a
  // numeric steady_mean_n (not a pass's summary).
  static PassSummary from_json(const nlohmann::json& j, const std::string& where);
};

// A pass job's summary: the first replica's figures at the top level, and for a job of several
// replicas (passes on other arrangements of the bed) each replica and their mean, spread and
// levels_off. The field is compared with the replicas' mean, not with whichever bed came first.
struct PassJobSummary {
  PassSummary first;
  std::vector<PassSummary> replicas;  // empty for a job of one pass
  std::optional<double> replica_mean_n, replica_spread_n;
  std::optional<bool> replica_levels_off;
  std::string soil_model;  // the calibrated soil model the job ran; empty: a printed preset

  // From the replicas' summaries (at least one; more than one fills the replica fields).
  static PassJobSummary of_replicas(std::vector<PassSummary> passes);
  // The steady draft the job stands for: the replicas' mean, else its one pass's.
  double mean_n() const { return replica_mean_n.value_or(first.steady_mean_n); }
  bool all_level_off() const { return replica_levels_off.value_or(first.levels_off); }
  nlohmann::json to_json() const;
  // Throws furrow::Error naming `where` when `j` is not a pass job's summary.
  static PassJobSummary from_json(const nlohmann::json& j, const std::string& where);
  // The same, or nothing for a summary that is not a pass job's (a calibration's, a soil test's).
  static std::optional<PassJobSummary> try_from_json(const nlohmann::json& j);
};

}  // namespace furrow::simlink
