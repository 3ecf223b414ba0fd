// furrow report: the study summary and every depth report as one self-contained HTML file.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/web/report.hpp"

namespace furrow::app {

void register_report(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Write the study summary and every depth report as one HTML file");
  struct Args {
    std::string db, out, axis = "time";
    analysis::AsabeD497 asabe;
    double f_i = 0;
  };
  auto a = std::make_shared<Args>();
  auto& as = a->asabe;
  cmd->add_option("--db", a->db, "SQLite database")->required();
  cmd->add_option("--out", a->out, "HTML file to write")->required();
  cmd->add_option("--axis", a->axis, "Depth charts against time or distance")->capture_default_str();
  cmd->add_option("--texture", as.texture, "ASABE D497 soil texture: fine, medium, coarse")->capture_default_str();
  cmd->add_option("--asabe-a", as.a, "ASABE D497 A")->capture_default_str();
  cmd->add_option("--asabe-b", as.b, "ASABE D497 B")->capture_default_str();
  cmd->add_option("--asabe-c", as.c, "ASABE D497 C")->capture_default_str();
  cmd->add_option("--asabe-fi", a->f_i, "ASABE D497 F_i (default: the texture's 1.0, 0.70, 0.45)");
  cmd->add_option("--asabe-range-pct", as.range_pct, "ASABE D497 range, percent")->capture_default_str();
  cmd->add_option("--tools", as.tools, "Number of tools W")->capture_default_str();
  cmd->callback([a] {
    if (!std::filesystem::exists(a->db)) throw Error(a->db + ": no such database");
    auto& as = a->asabe;
    if (as.texture != "fine" && as.texture != "medium" && as.texture != "coarse")
      throw Error("--texture: '" + as.texture + "' is not fine, medium or coarse");
    if (a->axis != "time" && a->axis != "distance") throw Error("--axis: '" + a->axis + "' is not time or distance");
    // The same ranges as the summary page's query parameters (web/src/report_model.cpp).
    auto within = [](const char* option, double v, double lo, double hi) {
      if (!(v >= lo && v <= hi))
        throw Error(std::string(option) + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
    };
    within("--asabe-a", as.a, -1e6, 1e6);
    within("--asabe-b", as.b, -1e6, 1e6);
    within("--asabe-c", as.c, -1e6, 1e6);
    within("--asabe-range-pct", as.range_pct, 0, 100);
    within("--tools", as.tools, 1, 100);
    if (a->f_i != 0) within("--asabe-fi", a->f_i, 0.01, 10), as.f_i = a->f_i;
    store::RunStore st(a->db);
    const std::string html = web::report_document(st, a->asabe, web::parse_axis(a->axis));
    // Written beside the target and renamed, so a reader never sees half a report.
    const std::string tmp = a->out + ".tmp";
    {
      std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
      if (!f) throw Error(a->out + ": cannot write");
      f << html;
      f.close();
      if (!f) throw Error(a->out + ": write failed");
    }
    std::filesystem::rename(tmp, a->out);
    std::printf("furrow report: wrote %s (%zu bytes)\n", a->out.c_str(), html.size());
  });
}

}  // namespace furrow::app
