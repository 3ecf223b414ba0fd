#pragma once
// The web report: the runs, one page per depth set-point (field curves, their average and
// the simulated curve on one chart with the steady windows), the study's comparison table
// with the ASABE D497 band, and the live view. Every chart is SVG drawn here; the pages hold
// no external reference (docs/api.md, "Report pages").
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/analysis/asabe.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_server.hpp"
#include "furrow/web/sim_result.hpp"

namespace furrow::web {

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
  std::string token;        // carried on links and API calls when the server wants one
};

// The field side at one depth: the complete runs' steady means (each over its window).
struct FieldStats {
  int runs = 0;
  double mean = 0, sd = 0, min = 0, max = 0, p2p = 0, speed = 0;  // p2p: mean peak-to-peak within the windows
};

// The simulation at one depth: the newest done job (else the newest job), and its figures
// from the result file (or the job's summary when the file cannot be read, with `error` why).
struct SimAtDepth {
  std::optional<jobs::Job> job;
  std::optional<SimCurve> result;
  std::string error;
  std::optional<double> mean, p2p, steady_start;
  std::optional<bool> levels_off;  // null until the job is done
  std::optional<double> trend_n, trend_share;
  bool rising() const { return levels_off && !*levels_off; }
};

// The study's comparison, built from the store once per request: one row per depth set-point
// (runs or jobs within 0.5 mm are one). The summary page, the report document, /api/summary
// and its CSV all render from it.
struct StudySummary {
  struct Row {
    double depth_setpoint_mm = 0, speed_mps = 0;
    std::optional<FieldStats> field;
    SimAtDepth sim;
    std::optional<double> relative_error_pct;  // |field - simulated| / field, when both exist
    double asabe_n = 0, asabe_low_n = 0, asabe_high_n = 0;
  };
  AsabeParams asabe;
  std::vector<Row> depths;
  nlohmann::json to_json() const;  // GET /api/summary (docs/api.md)
  std::string to_csv() const;      // ?format=csv
};
StudySummary study_summary(store::RunStore& st, const AsabeParams& asabe);

std::string runs_page(store::RunStore& st, std::optional<double> depth_mm, const PageOptions& o);
// Throws HttpError(404) when there are neither runs nor a simulation at that depth.
std::string depth_page(store::RunStore& st, double depth_mm, XAxis axis, const PageOptions& o);
std::string summary_page(store::RunStore& st, const AsabeParams& asabe, const PageOptions& o);
std::string live_page(const PageOptions& o);
// The study summary and every depth report as one HTML file with no external reference.
std::string report_document(store::RunStore& st, const AsabeParams& asabe, XAxis axis);

// A depth set-point in a path: a number of mm in (0, 2000); throws HttpError(400).
double parse_depth_mm(const std::string& s, const std::string& what);

// Registers the pages (/, /report/...), /api/summary and /api/runs/{id}/steady.
void add_report_routes(Router& router, store::RunStore& st);

}  // namespace furrow::web
