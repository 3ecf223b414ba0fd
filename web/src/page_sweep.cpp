// A sweep's page: draft against depth, one line per speed, with the field points and ASABE.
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
}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

std::string sweep_page(store::RunStore& st, std::int64_t id, const analysis::AsabeD497& asabe, const PageOptions& o) {
  const comparison::SweepGrid g = comparison::sweep_grid(st, id, asabe);
  const auto& spec = g.sweep["spec"];
  const std::vector<double> speeds = spec["speeds_mps"].get<std::vector<double>>();
  static const char* const colours[] = {"#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
  SvgChart ch(960, 440);
  ch.id("sweep-chart");
  ch.caption("Draft against depth, one line per speed: simulation, field runs on the grid, ASABE D497");
  ch.x_label("depth set-point / mm");
  ch.y_label("draft / N");
  ch.y_from_zero(true);
  for (std::size_t k = 0; k < speeds.size(); ++k) {
    const std::string colour = colours[k % 8], at = fmt(speeds[k], 2) + " m/s";
    std::vector<double> x, y, fx, fy, flo, fhi, ax, alo, ahi;
    for (const auto& p : g.points) {
      if (p.speed_mps != speeds[k]) continue;
      ax.push_back(p.depth_mm), alo.push_back(p.asabe_low_n), ahi.push_back(p.asabe_high_n);
      if (p.sim_mean_n) x.push_back(p.depth_mm), y.push_back(*p.sim_mean_n);
      if (p.field_mean_n) {
        fx.push_back(p.depth_mm), fy.push_back(*p.field_mean_n);
        flo.push_back(*p.field_mean_n - p.field_sd_n.value_or(0)), fhi.push_back(*p.field_mean_n + p.field_sd_n.value_or(0));
      }
    }
    ch.area("ASABE D497 +/-" + fmt(asabe.range_pct, 0) + " % at " + at, colour, ax, alo, ahi, 0.07);
    ch.line("simulated at " + at, colour, x, y, 1.8);
    ch.points("", colour, x, y, {}, {}, true, false);
    if (!fx.empty()) ch.points("field at " + at + ", bars: sd of the runs", colour, fx, fy, flo, fhi, false, true);
  }
  const std::string name = g.sweep["name"].get<std::string>();
  std::string body = "<h1>" + html_escape(name) + "</h1>\n<p>" + std::to_string(g.done) + " of " +
                     std::to_string(g.points.size()) + " grid points simulated; preset " +
                     html_escape(spec["soil_model"].get<std::string>().empty() ? spec["preset"].get<std::string>()
                                                                                : "soil model " + spec["soil_model"].get<std::string>()) +
                     (spec["tool"].get<std::string>().empty() ? "" : ", tool " + html_escape(spec["tool"].get<std::string>())) +
                     ". <a href=\"" + href("/api/sweeps/" + std::to_string(id) + "?format=csv", o) + "\">CSV</a> <a href=\"" +
                     href("/api/sweeps/" + std::to_string(id), o) + "\">JSON</a></p>\n" + ch.render() +
                     "<table><thead><tr><th>depth / mm</th><th>speed / (m/s)</th><th>job</th><th>state</th>"
                     "<th>simulated / N</th><th>field / N (runs)</th><th>ASABE D497 / N</th></tr></thead><tbody>\n";
  for (const auto& p : g.points) {
    body += "<tr><td>" + fmt(p.depth_mm, 0) + "</td><td>" + fmt(p.speed_mps, 2) + "</td><td>" +
            (p.job ? std::to_string(p.job->id) : "&ndash;") + "</td><td>" +
            (p.job ? std::string(jobs::job_state_name(p.job->state)) +
                         (p.job->state == jobs::JobState::running ? " " + fmt(100 * p.job->progress, 0) + " %" : "")
                   : "&ndash;") +
            "</td><td>" + num_or_dash(p.sim_mean_n, 0) + "</td><td>" +
            (p.field_mean_n ? mean_pm(*p.field_mean_n, p.field_sd_n) + " (" + std::to_string(p.field_runs) + ")" : "&ndash;") +
            "</td><td>" + fmt(p.asabe_n, 0) + " (" + fmt(p.asabe_low_n, 0) + " &ndash; " + fmt(p.asabe_high_n, 0) + ")</td></tr>\n";
  }
  body += "</tbody></table>\n";
  return page(name, nav(st, o), body);
}

}  // namespace furrow::web
