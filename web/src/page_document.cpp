// The report document (`furrow report`): the summary, the soil model and every depth in one HTML file.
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

std::string report_document(store::RunStore& st, const analysis::AsabeD497& asabe, XAxis axis) {
  PageOptions o;
  o.interactive = false;
  const auto sum = comparison::study_summary(st, asabe);
  std::string s = "<h1>furrow report: field draft against the DEM simulation</h1>\n<p class=\"note\">Generated " +
                  utc_now_iso8601() + " from " + html_escape(std::filesystem::path(st.db().path()).filename().string()) +
                  ". Sections: <a href=\"#summary\">study summary</a>";
  for (const auto& e : sum.depths) {
    const std::string d = depth_label(e.depth_setpoint_mm);
    s += ", <a href=\"#depth-" + d + "\">" + d + " mm</a>";
  }
  // The soil model follows the summary: the study's (the newest its jobs ran), else the newest
  // calibrated, as on /report/soil.
  std::optional<SoilView> soil;
  if (!store::SoilModels(st.db()).list().empty()) soil = load_soil(st, std::nullopt);
  if (soil) s += ", <a href=\"#soil\">soil model</a>";
  s += ".</p>\n<h2 id=\"summary\">Study summary</h2>\n";
  if (sum.depths.empty()) s += "<p>No runs or simulations.</p>\n";
  s += soil_line(st, sum, o, true);
  s += summary_table(sum, o, false);
  s += summary_chart(sum, "summary-chart");
  if (soil) s += "<h2 id=\"soil\">Soil model " + html_escape(soil->model.name) + "</h2>\n" + soil_body(*soil, o, true);
  for (const auto& e : sum.depths) {
    const double d = e.depth_setpoint_mm;
    s += "<h2 id=\"depth-" + depth_label(d) + "\">Depth " + depth_label(d) + " mm</h2>\n";
    s += depth_body(st, load_depth(st, d, axis), d, axis, o, true);
  }
  return page("Report", "", s);
}

}  // namespace furrow::web
