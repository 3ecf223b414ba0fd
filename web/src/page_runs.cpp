// The runs page: every run, or those at one depth.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "furrow/analysis/steady_state.hpp"
#include "furrow/common/text.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web::pages {
namespace {

// A run's start: the local time, its UTC on hover and, for a script, in `datetime`.
std::string started_html(const std::string& iso_utc) {
  return "<time datetime=\"" + html_escape(iso_utc) + "\" title=\"" + html_escape(utc_time_text(iso_utc)) + "\">" +
         html_escape(local_time_text(iso_utc)) + "</time>";
}

// The run's samples as `furrow export` writes them (docs/api.md, "GET /api/runs/{id}/export.csv").
std::string downloads_html(std::int64_t id, const PageOptions& o) {
  const std::string base = "/api/runs/" + std::to_string(id) + "/export.";
  return "<a class=\"export\" href=\"" + href(base + "csv", o) + "\" download>CSV</a> <a class=\"export\" href=\"" +
         href(base + "h5", o) + "\" download>HDF5</a>";
}

}  // namespace
}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string runs_page(store::RunStore& st, std::optional<double> depth, const PageOptions& o) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  std::string s = "<h1>Runs</h1>\n<p class=\"noprint\">Depth: ";
  s += depth ? "<a href=\"" + href("/report/runs", o) + "\">all</a>" : std::string("<b>all</b>");
  for (double d : study_depths(runs, {})) {
    s += " | ";
    if (depth && same_depth(*depth, d)) s += "<b>" + depth_label(d) + " mm</b>";
    else s += "<a href=\"" + href("/report/runs?depth_mm=" + depth_label(d), o) + "\">" + depth_label(d) + " mm</a>";
  }
  s += "</p>\n<table class=\"runs\"><tr><th>id</th><th class=\"l\">name</th><th class=\"l\">started</th>"
       "<th class=\"l\">state</th><th>depth / mm</th><th>speed / (m/s)</th><th>repeat</th><th>duration / s</th>"
       "<th>samples</th><th>frames lost</th><th>mean draft / N</th><th class=\"l\">simulation at its depth</th>"
       "<th class=\"l noprint\">download</th></tr>\n";
  std::map<std::pair<long, long>, std::string> sim_state;  // by depth and speed, in 0.1 mm and mm/s
  std::size_t shown = 0;
  for (const auto& r : runs) {
    if (depth && !same_depth(r.info.depth_setpoint_mm, *depth)) continue;
    ++shown;
    const auto key = std::make_pair(std::lround(r.info.depth_setpoint_mm * 10), std::lround(r.info.speed_setpoint_mps * 1000));
    if (!sim_state.count(key)) {
      auto j = q.for_depth(r.info.depth_setpoint_mm, r.info.speed_setpoint_mps);
      sim_state[key] = j ? "job " + std::to_string(j->id) + ": " + sim_state_text(j) : "none";
    }
    s += "<tr><td><a href=\"" + href("/report/depth/" + depth_label(r.info.depth_setpoint_mm), o) + "\">" +
         std::to_string(r.id) + "</a></td><td class=\"l\">" + html_escape(r.info.name) + "</td><td class=\"l\">" +
         started_html(r.started_at) + "</td><td class=\"l\">" + html_escape(store::run_state_name(r.state)) + "</td><td>" + depth_label(r.info.depth_setpoint_mm) + "</td><td>" +
         fmt(r.info.speed_setpoint_mps, 2) + "</td><td>" + std::to_string(r.info.repeat) + "</td><td>" +
         fmt(r.summary.duration_s, 2) + "</td><td>" + std::to_string(r.summary.sample_count) + "</td><td>" +
         std::to_string(r.summary.counters.frames_lost) + "</td><td>" + num_or_dash(r.summary.mean_draft_n, 0) +
         (r.summary.steady_manual ? " <span title=\"steady window set by hand\">(window by hand)</span>" : "") +
         "</td><td class=\"l\">" + html_escape(sim_state[key]) + "</td><td class=\"l noprint\">" + downloads_html(r.id, o) +
         "</td></tr>\n";
  }
  s += "</table>\n";
  if (shown == 0) s += "<p>No runs" + std::string(depth ? " at this depth" : "") + " yet.</p>\n";
  s += "<p class=\"note\">Started: the daemon's local time (UTC on hover). Mean draft: over the run's steady window "
       "(MSER-5, or set by hand on the depth report). Download: the run's samples as CSV or HDF5 "
       "(as <code>furrow export</code> writes them).</p>\n";
  return page("Runs", nav(st, o), s);
}

}  // namespace furrow::web
