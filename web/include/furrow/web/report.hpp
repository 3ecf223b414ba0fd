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
#include "furrow/comparison/study_summary.hpp"
#include "furrow/comparison/sweep_grid.hpp"
#include "furrow/web/http_server.hpp"

namespace furrow::web {

// The ASABE D497 band's parameters (furrow/analysis/asabe.hpp) from the query parameters texture, a, b, c, f_i, range_pct, tools (others ignored); throws
// HttpError(400) naming the parameter.
analysis::AsabeD497 asabe_from_query(const std::map<std::string, std::string>& query);

enum class XAxis { time, distance };
// "time" or "distance"; throws HttpError(400).
XAxis parse_axis(const std::string& s);

// The depth chart's x range: the span where the simulation and the field can be compared (the
// simulated pass in full, the field runs cut to it; the default), or the full field runs.
enum class XRange { compare, full };
// "compare" or "full"; throws HttpError(400).
XRange parse_range(const std::string& s);

struct PageOptions {
  bool interactive = true;  // steady-window handles and forms, live script (served pages)
};

// Table 1's bond as printed (simlink/presets/paper.json), shown beside a calibrated soil's. The
// report does not link the study library that reads presets, so the row is spelled here; a test
// holds it to that file.
struct Table1Bond {
  static constexpr double normal_stiffness_pa_per_m = 1e6, shear_stiffness_pa_per_m = 1e6;
  static constexpr double normal_strength_pa = 1e6, shear_strength_pa = 1e6;
};

// The comparison's formats (docs/api.md): GET /api/summary as JSON (its `tine_theory` and each
// row's `tine_draft_n`) and CSV (the last column `tine_draft_n`, empty without the theory), and a
// sweep's grid.
nlohmann::json summary_json(const comparison::StudySummary& s);
std::string summary_csv(const comparison::StudySummary& s);
nlohmann::json tine_json(const comparison::TineTheory& t);
nlohmann::json sweep_json(const comparison::SweepGrid& g);
std::string sweep_csv(const comparison::SweepGrid& g);

std::string runs_page(store::RunStore& st, std::optional<double> depth_mm, const PageOptions& o);
// Throws HttpError(404) when there are neither runs nor a simulation at that depth.
std::string depth_page(store::RunStore& st, double depth_mm, XAxis axis, const PageOptions& o,
                       XRange range = XRange::compare);
std::string summary_page(store::RunStore& st, const analysis::AsabeD497& asabe, const PageOptions& o);
// The calibrated soil model `name`, or without one the study's (the newest model its jobs ran,
// else the newest in the store): its parameters beside Table 1's bond, where it came from, its
// trials and where it was used. Throws HttpError(404) when there is no such model.
std::string soil_page(store::RunStore& st, const std::optional<std::string>& name, const PageOptions& o);
std::string live_page(const PageOptions& o);
// Draft against depth, one line per speed, the field points on the grid and the ASABE band.
std::string sweep_page(store::RunStore& st, std::int64_t sweep_id, const analysis::AsabeD497& asabe, const PageOptions& o);
// The study summary, the soil model (when there is one) and every depth report as one HTML
// file with no external reference.
std::string report_document(store::RunStore& st, const analysis::AsabeD497& asabe, XAxis axis);

// A depth set-point in a path: a number of mm in (0, 2000); throws HttpError(400).
double parse_depth_mm(const std::string& s, const std::string& what);

// Registers the pages (/, /report/...), /api/summary and /api/runs/{id}/steady.
void add_report_routes(Router& router, store::RunStore& st);

}  // namespace furrow::web
