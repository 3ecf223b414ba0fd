// furrow report: the study summary and every depth report as one self-contained HTML file.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/web/report.hpp"

namespace furrow::app {

void register_report(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Write the study summary and every depth report as one HTML file");
  struct Args {
    std::string db, out, axis = "time", texture = "medium", a, b, c, f_i, range_pct, tools;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--db", a->db, "SQLite database")->required();
  cmd->add_option("--out", a->out, "HTML file to write")->required();
  cmd->add_option("--axis", a->axis, "Depth charts against time or distance")->capture_default_str();
  cmd->add_option("--texture", a->texture, "ASABE D497 soil texture: fine, medium, coarse")->capture_default_str();
  cmd->add_option("--asabe-a", a->a, "ASABE D497 A (default 226)");
  cmd->add_option("--asabe-b", a->b, "ASABE D497 B (default 0)");
  cmd->add_option("--asabe-c", a->c, "ASABE D497 C (default 1.8)");
  cmd->add_option("--asabe-fi", a->f_i, "ASABE D497 F_i (default: the texture's 1.0, 0.70, 0.45)");
  cmd->add_option("--asabe-range-pct", a->range_pct, "ASABE D497 range, percent (default 50)");
  cmd->add_option("--tools", a->tools, "Number of tools W (default 1)");
  cmd->callback([a] {
    if (!std::filesystem::exists(a->db)) throw Error(a->db + ": no such database");
    std::map<std::string, std::string> q{{"texture", a->texture}};
    const std::pair<const char*, const std::string*> opt[] = {{"a", &a->a}, {"b", &a->b}, {"c", &a->c},
                                                             {"f_i", &a->f_i}, {"range_pct", &a->range_pct},
                                                             {"tools", &a->tools}};
    for (const auto& [k, v] : opt)
      if (!v->empty()) q[k] = *v;
    std::string html;
    try {
      const auto asabe = web::asabe_from_query(q);
      const auto axis = web::parse_axis(a->axis);
      store::RunStore st(a->db);
      html = web::report_document(st, asabe, axis);
    } catch (const web::HttpError& e) {
      throw Error(e.what());  // a bad option, named as the query parameter it maps to
    }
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
