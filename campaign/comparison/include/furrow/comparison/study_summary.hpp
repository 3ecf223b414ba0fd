#pragma once
// The study's comparison, built from the store once per request: one row per depth set-point
// (runs or jobs at the same depth, store::same_depth, are one), the field against the
// simulation and ASABE D497, the calibrated soil models the rows ran, and the classical tine
// theory beside them. The summary page, the report document, /api/summary and its CSV all
// render from it (web/).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/analysis/asabe.hpp"
#include "furrow/analysis/depth_trend.hpp"
#include "furrow/comparison/field_runs.hpp"
#include "furrow/comparison/simulation.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"

namespace furrow::comparison {

// The classical narrow-tine draft (Godwin & Spoor 1977, furrow/analysis/tine_theory.hpp) with the
// DEM soil's c and phi from its virtual triaxial test: a line beside field, simulation and ASABE.
struct TineTheory {
  std::string soil;  // the record's soil: the study's soil model, or the preset as printed
  std::int64_t record_id = 0;
  double cohesion_kpa = 0, friction_angle_deg = 0;
  // The record's residual envelope (the post-peak plateau), as fitted; shown beside c and phi,
  // not used by the theory. Null for a record without one.
  std::optional<double> residual_cohesion_kpa, residual_friction_angle_deg;
  double soil_tool_friction_deg = 0;  // delta = 2/3 phi
  double unit_weight_n_per_m3 = 0;    // particle density x (1 - the specimen's porosity) x g
  double particle_density_kg_per_m3 = 2760, porosity = 0;
  double width_m = 0.06, rake_deg = 23;  // the preset's point, else the study's
  struct Depth {
    double depth_mm = 0, speed_mps = 1, draft_n = 0;
  };
  std::vector<Depth> depths;  // one per row of the summary, in its order
  // Godwin & Spoor's draft at another depth and speed (the chart's line); throws
  // std::invalid_argument naming the field for a depth the theory does not take.
  double draft_n(double depth_mm, double speed_mps) const;
};

// How the draft grows with depth on one side of the comparison: draft = a d^n, d in metres,
// fitted over the summary's depths that have a mean (analysis::fit_power_law): the field's
// means, or one simulated soil's.
struct DepthTrend {
  // The simulated soil: a calibrated soil model's name, or the printed preset a job ran; empty
  // for the field.
  std::string soil;
  bool calibrated = false;  // soil is a calibrated soil model
  // The jobs' tool and overrides (empty: the parametric subsoiler, none): jobs that differ in
  // them are different simulations of the soil (another contact law, say), each its own trend.
  std::string tool;
  nlohmann::json overrides = nlohmann::json::object();
  struct Point {
    double depth_mm = 0, draft_n = 0;
    std::int64_t job_id = 0;         // the simulation's job; 0 for the field
    std::optional<bool> levels_off;  // the simulation's; null for the field
  };
  std::vector<Point> points;  // ascending depth, one per depth with a mean
  std::optional<analysis::PowerLawFit> fit;  // null with fewer than two depths
};

struct StudySummary {
  struct Row {
    double depth_setpoint_mm = 0, speed_mps = 0;
    std::optional<FieldStats> field;
    SimAtDepth sim;
    // (simulated - field) / field x 100, when both exist: positive where the simulation is above
    // the field. relative_error_pct is its magnitude (the API's older field).
    std::optional<double> signed_error_pct, relative_error_pct;
    double asabe_n = 0, asabe_low_n = 0, asabe_high_n = 0;
    SimRole role = SimRole::none;
  };
  analysis::AsabeD497 asabe;
  std::vector<Row> depths;
  // The calibrated soil models the rows' jobs ran, oldest first.
  std::vector<store::SoilModel> soil_models;
  // The newest of them (the study's soil model), or null.
  const store::SoilModel* soil_model() const { return soil_models.empty() ? nullptr : &soil_models.back(); }
  const store::SoilModel* model_named(const std::string& name) const { return find_model(soil_models, name); }
  // From the newest triaxial record of the study's soil model, else of the preset as printed
  // (docs/api.md, `tine_theory`); null when the store has no usable record. `depths[k]` is row k's.
  std::optional<TineTheory> tine;
  // The depth trends: the field's over its means, and one per simulated soil (every soil model
  // or printed preset a done pass job ran, newest soil first) over that soil's newest done pass
  // job at each of the rows' depths, chosen as a row chooses its simulation (any speed) among
  // that soil's jobs alone. So a soil shows its trend even where a newer soil's job is the row's.
  DepthTrend field_trend;
  std::vector<DepthTrend> sim_trends;
};
// (simulated - field) / field x 100; null for a field mean of 0.
std::optional<double> signed_error_pct(double field_mean, double simulated_mean);

// The rows, the soil models they ran and the tine theory, from the store.
StudySummary study_summary(store::RunStore& st, const analysis::AsabeD497& asabe);

}  // namespace furrow::comparison
