#pragma once
// The web report: the runs, one page per depth set-point (field curves, their average and
// the simulated curve on one chart with the steady windows), the study's comparison table
// with the ASABE D497 band, and the live view. Every chart is SVG drawn here; the pages hold
// no external reference (docs/api.md, "Report pages").
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "furrow/analysis/asabe.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_server.hpp"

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

// The study's comparison, one entry per depth set-point (GET /api/summary).
nlohmann::json study_summary(store::RunStore& st, const AsabeParams& asabe);
std::string summary_csv(const nlohmann::json& summary);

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
