#pragma once
// The web report: the runs, one page per depth set-point (field curves, their average and
// the simulated curve on one chart with the steady windows), the study's comparison table
// with the ASABE D497 band, the calibrated soil model, and the live view. Every chart is SVG
// drawn here; the pages hold no external reference (docs/api.md, "Report pages").
#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/analysis/asabe.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/store/soil_models.hpp"
#include "furrow/web/http_server.hpp"
#include "furrow/web/sim_result.hpp"

namespace furrow::web {

// One point of a sweep's grid: its job (the newest with the point's parameters), the simulated
// steady draft when done, the field runs at that depth and speed, and ASABE D497 there.
struct SweepPoint {
  double depth_mm = 0, speed_mps = 0;
  std::optional<jobs::Job> job;
  std::optional<double> sim_mean_n;
  int field_runs = 0;
  std::optional<double> field_mean_n, field_sd_n;
  double asabe_n = 0, asabe_low_n = 0, asabe_high_n = 0;
};
struct SweepGrid {
  nlohmann::json sweep;            // jobs::Sweep::to_json()
  std::vector<SweepPoint> points;  // depth by depth, each speed in turn
  int done = 0;
  nlohmann::json to_json() const;
  std::string to_csv() const;
};

// The ASABE D497 band's parameters (furrow/analysis/asabe.hpp), as the pages take them.
using AsabeParams = analysis::AsabeD497;
// From the query parameters texture, a, b, c, f_i, range_pct, tools (others ignored); throws
// HttpError(400) naming the parameter.
AsabeParams asabe_from_query(const std::map<std::string, std::string>& query);

enum class XAxis { time, distance };
// "time" or "distance"; throws HttpError(400).
XAxis parse_axis(const std::string& s);

struct PageOptions {
  bool interactive = true;  // steady-window handles and forms, live script (served pages)
};

// The field side at one depth: the complete runs' steady means (each over its window).
struct FieldStats {
  int runs = 0;
  double mean = 0, sd = 0, min = 0, max = 0, p2p = 0, speed = 0;  // p2p: mean peak-to-peak within the windows
};

// The simulation at one depth: the newest done job (else the newest job), and its figures
// from the result file (or the job's summary when the file cannot be read, with `error` why).
// A job of several replicas (passes on other arrangements of the bed) is judged by the replicas' mean: the
// field is compared with that, not with whichever bed came first.
struct SimAtDepth {
  struct Replica {
    double mean_n = 0;
    bool levels_off = false;
    std::string file;  // its result file (the first replica's is the job's result_path)
  };
  std::optional<jobs::Job> job;
  std::optional<SimCurve> result;  // the first replica's file
  std::string error;
  // mean: the replicas' mean when the job ran several; p2p and steady_start: the first
  // replica's (the curve drawn).
  std::optional<double> mean, p2p, steady_start;
  std::optional<bool> levels_off;  // every replica's; null until the job is done
  std::optional<double> trend_n, trend_share;  // the first replica's
  std::vector<Replica> replicas;  // from the job's summary; empty for a job of one pass
  std::optional<double> spread_n;  // the replicas' sample standard deviation (none for one pass)
  std::string soil_model;  // the calibrated soil model the job ran; empty: a printed preset
  bool rising() const { return levels_off && !*levels_off; }
  // Passes the job ran (or, not done yet, will run).
  int replica_count() const {
    if (!replicas.empty()) return static_cast<int>(replicas.size());
    if (job && job->state != jobs::JobState::done) return std::max(1, job->params.replicas);
    return 1;
  }
};

// What a depth's simulated value is to the calibrated soil: the depth its strength was fitted
// at (agreement there is by construction), a depth it was not fitted to (a prediction), or no
// calibrated soil at all (Table 1 as printed). `none`: no job, or its model is not in the store.
enum class SimRole { none, as_printed, training, held_out };
// "as printed", "training", "held-out"; "" for none.
const char* sim_role_name(SimRole r);

// Table 1's bond as printed (simlink/presets/paper.json), shown beside a calibrated soil's. The
// report does not link the study library that reads presets, so the row is spelled here; a test
// holds it to that file.
struct Table1Bond {
  static constexpr double normal_stiffness_pa_per_m = 1e6, shear_stiffness_pa_per_m = 1e6;
  static constexpr double normal_strength_pa = 1e6, shear_strength_pa = 1e6;
};

// The classical narrow-tine draft (Godwin & Spoor 1977, furrow/analysis/tine_theory.hpp) with the
// DEM soil's c and phi from its virtual triaxial test: a line beside field, simulation and ASABE on
// the summary (docs/api.md, `tine_theory`).
struct TineTheory {
  std::string soil;  // the record's soil: the study's soil model, or the preset as printed
  std::int64_t record_id = 0;
  double cohesion_kpa = 0, friction_angle_deg = 0;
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
  nlohmann::json to_json() const;
};

// The study's comparison, built from the store once per request: one row per depth set-point
// (runs or jobs within 0.5 mm are one), and the tine theory beside them. The summary page, the
// report document (`furrow report`), /api/summary and its CSV all render from it.
struct StudySummary {
  struct Row {
    double depth_setpoint_mm = 0, speed_mps = 0;
    std::optional<FieldStats> field;
    SimAtDepth sim;
    std::optional<double> relative_error_pct;  // |field - simulated| / field, when both exist
    double asabe_n = 0, asabe_low_n = 0, asabe_high_n = 0;
    SimRole role = SimRole::none;
  };
  AsabeParams asabe;
  std::vector<Row> depths;
  // The calibrated soil models the rows' jobs ran, oldest first.
  std::vector<store::SoilModel> soil_models;
  // The newest of them (the study's soil model), or null.
  const store::SoilModel* soil_model() const { return soil_models.empty() ? nullptr : &soil_models.back(); }
  const store::SoilModel* model_named(const std::string& name) const;
  // From the newest triaxial record of the study's soil model, else of the preset as printed
  // (docs/api.md, `tine_theory`); null when the store has no usable record. `depths[k]` is row k's.
  std::optional<TineTheory> tine;
  // GET /api/summary (docs/api.md): the top-level `tine_theory` and each row's `tine_draft_n`
  // from `tine` (null without it).
  nlohmann::json to_json() const;
  std::string to_csv() const;  // ?format=csv; the last column `tine_draft_n` (empty without it)
};
// The rows, the soil models they ran and the tine theory, from the store.
StudySummary study_summary(store::RunStore& st, const AsabeParams& asabe);

std::string runs_page(store::RunStore& st, std::optional<double> depth_mm, const PageOptions& o);
// Throws HttpError(404) when there are neither runs nor a simulation at that depth.
std::string depth_page(store::RunStore& st, double depth_mm, XAxis axis, const PageOptions& o);
std::string summary_page(store::RunStore& st, const AsabeParams& asabe, const PageOptions& o);
// The calibrated soil model `name`, or without one the study's (the newest model its jobs ran,
// else the newest in the store): its parameters beside Table 1's bond, where it came from, its
// trials and where it was used. Throws HttpError(404) when there is no such model.
std::string soil_page(store::RunStore& st, const std::optional<std::string>& name, const PageOptions& o);
std::string live_page(const PageOptions& o);
// A sweep's grid; throws HttpError(404) for an unknown sweep.
SweepGrid sweep_grid(store::RunStore& st, std::int64_t sweep_id, const AsabeParams& asabe);
// Draft against depth, one line per speed, the field points on the grid and the ASABE band.
std::string sweep_page(store::RunStore& st, std::int64_t sweep_id, const AsabeParams& asabe, const PageOptions& o);
// The study summary, the soil model (when there is one) and every depth report as one HTML
// file with no external reference.
std::string report_document(store::RunStore& st, const AsabeParams& asabe, XAxis axis);

// A depth set-point in a path: a number of mm in (0, 2000); throws HttpError(400).
double parse_depth_mm(const std::string& s, const std::string& what);

// Registers the pages (/, /report/...), /api/summary and /api/runs/{id}/steady.
void add_report_routes(Router& router, store::RunStore& st);

}  // namespace furrow::web
