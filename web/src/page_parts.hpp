#pragma once
// What the report's pages share (web/src/page_*.cpp, one file per page): the HTML frame and
// its small parts, and the blocks one page lends another (the report document gathers the
// summary, soil and depth bodies). Internal to web.
#include <optional>
#include <string>

#include "report_model.hpp"

namespace furrow::web::pages {

// ---- parts ------------------------------------------------------------------
std::string query_value(const std::string& v);
std::string href(const std::string& path, const PageOptions&);
std::string nav(store::RunStore& st, const PageOptions& o);
std::string page(const std::string& title, const std::string& nav_html, const std::string& body, const std::string& script = "");
std::string num_or_dash(const std::optional<double>& v, int dec);
std::string sim_state_text(const std::optional<jobs::Job>& j);
std::string sci_html(double v, int decimals = 2);
std::string mean_pm(double mean, const std::optional<double>& pm, int dec = 0);
std::string soil_href(const store::SoilModel& m, const PageOptions& o, bool in_document, bool only_model);
std::string role_html(SimRole role, const std::string& model_name);
// A calibrated soil model's readable label (web::soil_model_label), its full name on hover.
std::string soil_label_html(const store::SoilModel& m);

// ---- depth ------------------------------------------------------------------
// `range`: the x range drawn (compare_range), else the whole of every curve.
std::string depth_chart_svg(const DepthView& v, double depth, XAxis axis, bool interactive, const std::string& id,
                            const std::optional<std::pair<double, double>>& range);
std::string depth_tables(const DepthView& v, XAxis axis, bool interactive);
// In the report document (`in_document`) the compared range is drawn, and the full runs folded under it.
std::string depth_body(store::RunStore&, const DepthView& v, double depth, XAxis axis, const PageOptions& o,
                       bool in_document, XRange range = XRange::compare);

// ---- summary ----------------------------------------------------------------
std::string tine_note(const std::optional<TineTheory>& t, const PageOptions& o, bool links);
std::string trend_table(const StudySummary& sum);
std::string summary_table(const StudySummary& sum, const PageOptions& o, bool links);  // with the trend table
std::string summary_chart(const StudySummary& sum, const std::string& id);
std::string asabe_form(const analysis::AsabeD497& a, const PageOptions& o);

// ---- soil -------------------------------------------------------------------
// Whether a model's soil has its cohesion in the contacts (the cohesive law) rather than in
// cemented bonds (models stored before the law was recorded are cemented).
bool cohesive_model(const store::SoilModel& m);
// Its one unknown, in words ("contact cohesion", "bond strength").
std::string soil_unknown(const store::SoilModel& m);
std::string sci_or_dash(const std::optional<double>& v);
std::string soil_chart(const SoilView& v, const std::string& id);
std::string soil_parameters(const store::SoilModel& m);
std::string lab_q_chart(const TriaxialView& v, const std::string& id);
std::string lab_mohr_chart(const TriaxialView& v, const std::string& id);
std::string lab_c(const TriaxialView* v);
std::string lab_phi(const TriaxialView* v);
std::string lab_record(const TriaxialView* v, const std::string& title, const std::string& command, const std::string& h,
                       const std::string& id);
std::string lab_section(const SoilView& v, bool in_document);
std::string soil_body(const SoilView& v, const PageOptions& o, bool in_document);
std::string soil_line(store::RunStore& st, const StudySummary& sum, const PageOptions& o, bool in_document);

}  // namespace furrow::web::pages
