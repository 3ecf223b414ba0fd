// The pages' frame and small parts: navigation, the page, numbers and links in HTML.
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
#include "furrow/web/report_text.hpp"
#include "furrow/web/svg_chart.hpp"
#include "page_parts.hpp"
#include "web_assets.hpp"

namespace furrow::web::pages {
// ---- HTML ------------------------------------------------------------------------------------




// A value for a query string (a soil model's "2.1e+05" would otherwise arrive as a space).
std::string query_value(const std::string& v) { return percent_encoded(v); }

// Links never carry the token: the server keeps it in a cookie (docs/api.md, "Token").
std::string href(const std::string& path, const PageOptions&) { return html_escape(path); }


std::string nav(store::RunStore& st, const PageOptions& o) {
  const auto runs = st.list_runs();
  jobs::JobQueue q(st.db());
  std::string s = "<nav><a href=\"" + href("/report/summary", o) + "\">Study summary</a><a href=\"" +
                  href("/report/runs", o) + "\">Runs</a><a href=\"" + href("/report/live", o) + "\">Live</a>";
  if (!store::SoilModels(st.db()).list().empty()) s += "<a href=\"" + href("/report/soil", o) + "\">Soil model</a>";
  for (double d : study_depths(runs, q.list()))
    s += "<a href=\"" + href("/report/depth/" + depth_label(d), o) + "\">" + depth_label(d) + " mm</a>";
  for (const auto& sw : jobs::Sweeps(st.db()).list())
    s += "<a href=\"" + href("/report/sweep/" + std::to_string(sw.id), o) + "\">" + html_escape(sw.name) + "</a>";
  return s + "</nav>\n";
}

std::string page(const std::string& title, const std::string& nav_html, const std::string& body, const std::string& script) {
  std::string p = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta name=\"viewport\" "
                  "content=\"width=device-width, initial-scale=1\">\n<title>" +
                  html_escape(title) + " - furrow</title>\n<style>\n" + assets::report_css + "</style>\n";
  if (!script.empty()) p += std::string("<script>\n") + assets::error_trap_js + "</script>\n";
  p += "</head><body>\n" + nav_html + "<pre id=\"js-errors\" class=\"err\" hidden></pre>\n" + body;
  if (!script.empty()) p += std::string("<script>\n") + assets::api_js + script + "</script>\n";
  return p + "</body></html>\n";
}

std::string num_or_dash(const std::optional<double>& v, int dec) { return v ? fmt(*v, dec) : "&ndash;"; }

std::string sim_state_text(const std::optional<jobs::Job>& j) {
  if (!j) return "none";
  std::string s = jobs::job_state_name(j->state);
  if (j->state == jobs::JobState::running) s += " (" + fmt(100.0 * j->progress, 0) + " %)";
  return s;
}

// A value of a wide range (strengths, stiffnesses) as m &times; 10<sup>e</sup>.
std::string sci_html(double v, int decimals) {
  if (!(v != 0) || !std::isfinite(v)) return fmt(v, decimals);
  int e = static_cast<int>(std::floor(std::log10(std::abs(v))));
  double m = v / std::pow(10.0, e);
  if (std::abs(m) >= 10 - 0.5 * std::pow(10.0, -decimals)) m /= 10, ++e;  // 9.996 rounds up to the next power
  return fmt(m, decimals) + " &times; 10<sup>" + std::to_string(e) + "</sup>";
}

std::string mean_pm(double mean, const std::optional<double>& pm, int dec) {
  return fmt(mean, dec) + (pm ? " &plusmn; " + fmt(*pm, dec) : std::string());
}

// Where a soil model's page is: the served page, or its section of the report document.
std::string soil_href(const store::SoilModel& m, const PageOptions& o, bool in_document, bool only_model) {
  if (in_document) return "#soil";
  return href(only_model ? "/report/soil" : "/report/soil?name=" + query_value(m.name), o);
}

// The role of a row's simulation, in the table: what its agreement with the field means.
std::string role_html(SimRole role, const std::string& model_name) {
  switch (role) {
    case SimRole::training:
      return "training";
    case SimRole::held_out:
      return "held-out prediction";
    case SimRole::as_printed:
      return "Table 1 as printed";
    case SimRole::none:
      break;
  }
  return model_name.empty() ? "&ndash;" : "soil model " + html_escape(model_name) + " (not in the store)";
}

std::string soil_label_html(const store::SoilModel& m) {
  return "<span class=\"soil-label\" title=\"soil model " + html_escape(m.name) + "\">" + html_escape(soil_model_label(m)) +
         "</span>";
}

}  // namespace furrow::web::pages

namespace furrow::web {

using namespace pages;

}  // namespace furrow::web
