#pragma once
// The pages' own models, inside web: the depth view (curves in the chart's axis), the soil
// model's view, and what the views share. The comparison they show is furrow_comparison's
// (furrow/comparison/: the study summary, the simulation at a depth, the soil's records).
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/store/depth_setpoint.hpp"
#include "furrow/store/soil_tests.hpp"
#include "furrow/comparison/simulation.hpp"
#include "furrow/comparison/soil_records.hpp"
#include "furrow/comparison/study_summary.hpp"
#include "furrow/web/report.hpp"
#include "furrow/web/svg_chart.hpp"

namespace furrow::web {

using comparison::DepthTrend;
using comparison::FieldStats;
using comparison::SimAtDepth;
using comparison::SimRole;
using comparison::StudySummary;
using comparison::TineTheory;
using comparison::TriaxialView;
using comparison::field_stats;
using comparison::find_model;
using comparison::newest_triaxial;
using comparison::number_at;
using comparison::sim_at;
using comparison::study_depths;
using comparison::sim_role;
using comparison::sim_role_name;
using comparison::soil_trials;
using store::same_depth;

// "220" or "220.5": a depth set-point in links, labels and messages.
std::string depth_label(double depth_mm);
extern const char* const kRunColours[8];
extern const char* const kSimColour;
extern const char* const kRisingSimColour;  // the simulation's colour, pale: not a steady value
extern const char* const kAverageColour;
extern const char* const kReplicaColour;  // a job's other replicas, pale beside its first
extern const char* const kSoilColour;     // simulations with a calibrated soil, on the summary chart
extern const char* const kTineColour;     // the tine theory's line, on the summary chart
extern const char* const kResidualColour; // the residual Mohr-Coulomb envelope, beside the peaks' (kAverageColour)

// A curve on the depth chart, in the chosen axis: x = (t - entry) * scale.
struct Curve {
  std::string label, colour;
  std::vector<double> t, y;  // full data, in the curve's own time
  double entry = 0, scale = 1;
  double win_start = 0, win_end = 0, mean = 0;  // window in the curve's own time
  std::size_t win_samples = 0;
  std::optional<double> sd, p2p;
  std::optional<double> trend_share;  // of the window: does it level off (analysis::SteadyState)?
  std::string rule;                   // how a simulated curve's window was found, for the table
  const store::RunRow* run = nullptr;
  std::vector<double> x() const {
    std::vector<double> v(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) v[i] = (t[i] - entry) * scale;
    return v;
  }
  double ax(double tt) const { return (tt - entry) * scale; }
};

// The straight-line trend's share of a window's variance, over the samples with t in
// [t0, t1]; empty with fewer than 3 of them.
std::optional<double> window_trend_share(const std::vector<double>& t, const std::vector<double>& y, double t0,
                                         double t1);
std::size_t count_in(const std::vector<double>& t, double a, double b);
// The pointwise mean of the curves on a common grid over the x range they all cover.
void average_curve(const std::vector<std::vector<double>>& xs, const std::vector<const std::vector<double>*>& ys,
                   std::vector<double>& gx, std::vector<double>& gy);

// One depth set-point: its runs, their curves, and the simulated curve (the first replica's,
// and the other replicas' beside it).
struct DepthView {
  std::vector<Curve> field;
  std::optional<Curve> sim;
  std::vector<Curve> sim_replicas;          // replicas 2.. of the job, each from its own file
  std::vector<std::string> replica_errors;  // replicas not drawn, and why
  SimAtDepth sim_info;
  std::optional<store::SoilModel> soil_model;  // the model the job ran, when it is in the store
  SimRole role = SimRole::none;
  std::vector<store::RunRow> runs;  // every run at the depth
  std::optional<FieldStats> stats;
};
// The x range (in the view's axis) where field and simulation can be compared: from the
// earlier of the tool's entry and the simulated curves' first sample to their last, with 4 %
// of that on either side, so the simulated pass (each replica) is drawn in full. Null without a
// simulated curve.
std::optional<std::pair<double, double>> compare_range(const DepthView& v);
// Throws HttpError(404) when there are neither runs nor a simulation at that depth.
DepthView load_depth(store::RunStore& st, double depth, XAxis axis);

// The soil model's page: the model, every model in the store, its trials, the study's rows
// (with the default ASABE band) to find where it was used, and the soil laboratory's newest
// triaxial record of the model and of its base preset as printed.
struct SoilView {
  store::SoilModel model;
  std::vector<store::SoilModel> all;  // oldest first
  std::vector<simlink::StrengthTrial> trials;
  StudySummary summary;
  std::optional<TriaxialView> lab_model, lab_base;
  std::string db_path;  // for the command that makes a record
};
// `name`, else the study's model (the newest its jobs ran), else the newest in the store;
// throws HttpError(404) when there is none or no model of that name.
SoilView load_soil(store::RunStore& st, const std::optional<std::string>& name);

}  // namespace furrow::web
