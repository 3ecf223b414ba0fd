// `furrow sim-plot --out FILE.svg RESULT.h5...`: the draft curves of simulation results on one
// chart, each with its steady window shaded and its steady mean drawn, and the study's simulated
// value at the same depth (if it has one) as a dashed line. Used for docs/ and the README.
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "commands.hpp"
#include "furrow/common/error.hpp"
#include "furrow/simlink/subsoiler.hpp"
#include "furrow/web/svg_chart.hpp"

namespace furrow::app {

void register_sim_plot(CLI::App& app) {
  auto* cmd = app.add_subcommand("sim-plot", "Draw simulated draft curves (result files) as one SVG chart");
  struct Args {
    std::vector<std::string> files;
    std::string out, title, csv;
    bool no_study = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("RESULT", a->files, "result HDF5 files of furrow sim")->required();
  cmd->add_option("--out", a->out, "SVG file")->required();
  cmd->add_option("--csv", a->csv, "also write the curves as CSV (file, t_s, tool_x_m, draft_n, vertical_n, lateral_n, bonds_broken, far_wall_n, bin_drag_n)");
  cmd->add_option("--title", a->title, "caption");
  cmd->add_flag("--no-study", a->no_study, "leave out the study's simulated values");
  cmd->callback([a] {
    // The study's Table 2, simulated draft at 1 m/s.
    const std::map<int, double> study{{180, 2750}, {220, 3630}, {260, 5040}};
    const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
    web::SvgChart chart(900, 420);
    chart.x_label("time since start of pass (s)");
    chart.y_label("draft (N)");
    chart.y_from_zero(true);
    if (!a->title.empty()) chart.caption(a->title);
    int k = 0;
    std::ofstream csv;
    if (!a->csv.empty()) {
      csv.open(a->csv);
      if (!csv) throw Error(a->csv + ": cannot write");
      csv << "file,t_s,tool_x_m,draft_n,vertical_n,lateral_n,bonds_broken,far_wall_n,bin_drag_n\n";
    }
    for (const auto& f : a->files) {
      const auto c = simlink::read_draft_curve(f);
      if (csv.is_open())
        for (std::size_t i = 0; i < c.time_s.size(); ++i)
          csv << f << ',' << c.time_s[i] << ',' << c.tool_x_m[i] << ',' << c.draft_n[i] << ',' << c.vertical_n[i] << ','
              << c.lateral_n[i] << ',' << c.bonds_broken[i] << ','
              << (i < c.far_wall_n.size() ? c.far_wall_n[i] : 0.0) << ',' << (i < c.bin_drag_n.size() ? c.bin_drag_n[i] : 0.0)
              << '\n';
      // One line per curve: its window and whether it levels off (docs/subsoiler.md).
      std::printf("%s: %.0f mm, window from %.3f s, mean %.0f N, straight-line rise %.0f N (%.3f of its variance): %s\n",
                  f.c_str(), c.depth_mm, c.steady_start_s, c.steady_mean_n, c.steady_trend_n, c.steady_trend_share,
                  c.levels_off ? "levels off" : "does not level off");
      const std::string col = colours[k++ % 6];
      const int d = int(std::lround(c.depth_mm));
      chart.line(std::to_string(d) + " mm (" + c.preset + "), " +
                     (c.levels_off ? "steady mean " : "does not level off; window mean ") + web::fmt(c.steady_mean_n, 0) + " N",
                 col,
                 c.time_s, c.draft_n, 1.0);
      const double t1 = c.time_s.empty() ? 0 : c.time_s.back();
      chart.x_band(c.steady_start_s, t1, col, 0.06);
      chart.h_segment(c.steady_start_s, t1, c.steady_mean_n, col, 2.5);
      if (!a->no_study)
        if (auto it = study.find(d); it != study.end()) chart.h_segment(c.steady_start_s, t1, it->second, col, 1.5, true);
    }
    if (!a->no_study) chart.legend_note("dashed: the study's simulated draft (Table 2)", "#444444", false);
    std::string svg = chart.render();
    // A file of its own needs the namespace the inline page charts leave out.
    if (const auto p = svg.find("<svg"); p != std::string::npos && svg.find("xmlns") == std::string::npos)
      svg.insert(p + 4, " xmlns=\"http://www.w3.org/2000/svg\"");
    std::ofstream out(a->out);
    out << svg;
    if (!out) throw Error(a->out + ": cannot write");
    std::printf("%zu curves -> %s\n", a->files.size(), a->out.c_str());
  });
}

}  // namespace furrow::app
