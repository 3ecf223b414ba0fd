// `furrow report` writes one self-contained HTML file; `furrow serve` serves the report pages.
#include <gtest/gtest.h>

#include <algorithm>

#include <fstream>

#include <filesystem>
#include <regex>

#include <nlohmann/json.hpp>

#include "furrow/analysis/depth_trend.hpp"
#include "furrow/store/soil_tests.hpp"
#include "furrow/web/http_client.hpp"
#include "furrow/web/report.hpp"
#include "furrow/web/svg_chart.hpp"
#include "support/daemon.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"
#include "web/fixtures.hpp"

using namespace furrow;
using namespace furrow::testing;

TEST(ReportCommand, WritesOneSelfContainedFileWithEveryDepth) {
  TempDir dir;
  {
    store::RunStore st(dir.file("s.db"));
    add_study(st, dir.path().string());
  }
  const auto r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("report.html"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + dir.file("report.html")), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir.file("report.html.tmp")));
  const std::string html = slurp(dir.file("report.html"));
  ASSERT_GT(html.size(), 10000u);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  // The summary and the three depth reports, each with its chart.
  EXPECT_EQ(count_of(html, "<table class=\"summary\">"), 1u);
  EXPECT_NE(html.find("id=\"summary-chart\""), std::string::npos);
  for (const char* d : {"180", "220", "260"}) {
    EXPECT_NE(html.find("<h2 id=\"depth-" + std::string(d) + "\">"), std::string::npos) << d;
    EXPECT_NE(html.find("id=\"depth-chart-" + std::string(d) + "\""), std::string::npos) << d;
    EXPECT_NE(html.find("<a href=\"#depth-" + std::string(d) + "\">"), std::string::npos) << d;
  }
  // Per depth: two runs, their average, the simulation, over the simulated pass and again in the
  // full runs folded under it; and the ASABE nominal line of the summary chart.
  EXPECT_EQ(count_of(html, "<details class=\"full-runs\">"), 3u);
  EXPECT_EQ(count_of(html, "<path class=\"curve\""), 3u * 2 * 4 + 1);
  EXPECT_NE(html.find("<td>3630</td>"), std::string::npos);
  // The depth trend under the summary: the field's n from the store's run means (the mean of
  // each depth's two), and the simulation's from its three jobs (2750 / 3630 / 5040 N).
  {
    store::RunStore st(dir.file("s.db"));
    std::vector<double> d, f;
    const auto runs = st.list_runs();
    for (std::size_t k = 0; k + 1 < runs.size(); k += 2) {
      d.push_back(runs[k].info.depth_setpoint_mm / 1000);
      f.push_back((*runs[k].summary.mean_draft_n + *runs[k + 1].summary.mean_draft_n) / 2);
    }
    ASSERT_EQ(d.size(), 3u);
    const auto field = analysis::fit_power_law(d, f), sim = analysis::fit_power_law(d, std::vector<double>{2750, 3630, 5040});
    ASSERT_TRUE(field && sim);
    EXPECT_NE(html.find("<tr class=\"trend-field\"><td class=\"l\">field (the means of its runs)</td><td class=\"trend-n\">" +
                        web::fmt(field->exponent, 2) + "</td>"),
              std::string::npos);
    EXPECT_NE(html.find("simulated, preset quick as printed</td><td class=\"trend-n\">" + web::fmt(sim->exponent, 2) + "</td>"),
              std::string::npos);
  }
  // Self-contained: no URL of any host, nothing loaded, no script, no handles to drag.
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("class=\"handle\""), std::string::npos);
  std::smatch m;
  const std::regex attr(R"re(\s(src|href|xlink:href)="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator(); ++it)
    EXPECT_EQ((*it)[2].str().rfind("#", 0), 0u) << "reference outside the file: " << (*it)[0].str();
  const std::regex url(R"re(url\(([^)]*)\))re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), url); it != std::sregex_iterator(); ++it)
    EXPECT_EQ((*it)[1].str().rfind("#", 0), 0u) << (*it)[0].str();

  // Against distance, and another ASABE texture.
  const auto d = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("d.html") +
                                 " --axis distance --texture fine --asabe-range-pct 20",
                             dir);
  ASSERT_EQ(d.status, 0) << d.err;
  const std::string dh = slurp(dir.file("d.html"));
  EXPECT_NE(dh.find("distance travelled since entry / m"), std::string::npos);
  EXPECT_NE(dh.find("ASABE D497 (fine)"), std::string::npos);
  EXPECT_NE(dh.find("<td>5485 (4388 &ndash; 6582)</td>"), std::string::npos);
}

TEST(ReportCommand, BadOptionsFailNamingThem) {
  TempDir dir;
  { store::RunStore st(dir.file("s.db")); }
  auto r = run_command(furrow_exe() + " report --db " + dir.file("nope.db") + " --out " + dir.file("o.html"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("nope.db: no such database"), std::string::npos) << r.err;
  r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("o.html") + " --texture loam", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("texture"), std::string::npos) << r.err;
  r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("o.html") + " --axis depth", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("axis"), std::string::npos) << r.err;
  r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("no/such/dir/o.html"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.html")));
  // An empty study is still a report.
  r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("e.html"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(slurp(dir.file("e.html")).find("No runs or simulations."), std::string::npos);
}

// The tine theory is part of the study summary: the report the command writes, /api/summary
// (JSON and CSV) from the daemon on the same store, and StudySummary's own to_json and to_csv
// all give the same line.
TEST(ReportCommand, CarriesTheSameTineTheoryAsTheApi) {
  TempDir dir;
  std::int64_t record = 0;
  {
    store::RunStore st(dir.file("s.db"));
    add_study(st, dir.path().string());  // jobs on the quick preset as printed
    store::SoilTests lab(st.db());
    lab.add(make_triaxial_record("quick", 3.0, 28.0));  // older: not used
    record = lab.add(make_triaxial_record("quick", 12.5, 30.5, {25, 50, 100}, 0.41, 5000, 0.7));
  }
  const auto r = run_command(furrow_exe() + " report --db " + dir.file("s.db") + " --out " + dir.file("report.html"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = slurp(dir.file("report.html"));

  nlohmann::json sum;
  std::string csv;
  {
    Daemon d(furrow_exe(), {"--db", dir.file("s.db"), "--journal-dir", dir.file("j"), "--port", "0"}, dir.file("serve.log"));
    const auto ep = d.endpoint();
    const auto j = web::http_request(ep, "GET", "/api/summary");
    ASSERT_EQ(j.status, 200) << j.body;
    sum = nlohmann::json::parse(j.body);
    const auto c = web::http_request(ep, "GET", "/api/summary?format=csv");
    ASSERT_EQ(c.status, 200) << c.body;
    csv = c.body;
  }
  const auto& t = sum["tine_theory"];
  ASSERT_TRUE(t.is_object()) << sum.dump(2);
  EXPECT_EQ(t["soil"], "quick");
  EXPECT_EQ(t["cohesion_kpa"], 12.5);
  EXPECT_EQ(t["friction_angle_deg"], 30.5);
  EXPECT_EQ(t["residual_cohesion_kpa"], 0.7);
  EXPECT_EQ(t["residual_friction_angle_deg"], 30.5);
  ASSERT_EQ(sum["depths"].size(), 3u);
  ASSERT_EQ(t["depths"].size(), 3u);

  // The summary itself, as the command builds it, gives the API's JSON and CSV.
  {
    store::RunStore st(dir.file("s.db"));
    const auto own = comparison::study_summary(st, analysis::AsabeD497{});
    ASSERT_TRUE(own.tine);
    EXPECT_EQ(own.tine->record_id, record);
    EXPECT_EQ(web::summary_json(own), sum);
    EXPECT_EQ(web::summary_csv(own), csv);
  }

  // The CSV's last column and the report's table column: each row's tine_draft_n.
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < csv.size();) {
    const auto nl = csv.find('\n', at);
    lines.push_back(csv.substr(at, nl - at));
    at = nl == std::string::npos ? csv.size() : nl + 1;
  }
  ASSERT_EQ(lines.size(), 4u) << csv;
  // The tine column by its name (columns added later follow it); no cell here is quoted.
  auto cells = [](const std::string& line) {
    std::vector<std::string> out(1);
    for (char c : line)
      if (c == ',') out.emplace_back();
      else out.back().push_back(c);
    return out;
  };
  const auto head = cells(lines[0]);
  const auto tine_col = static_cast<std::size_t>(std::find(head.begin(), head.end(), "tine_draft_n") - head.begin());
  ASSERT_LT(tine_col, head.size()) << lines[0];
  EXPECT_EQ(count_of(html, "<th class=\"tine\">tine theory (Godwin &amp; Spoor) / N</th>"), 1u);
  EXPECT_EQ(count_of(html, "<td class=\"tine\">"), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& row = sum["depths"][k];
    ASSERT_TRUE(row["tine_draft_n"].is_number()) << k;
    const double v = row["tine_draft_n"].get<double>();
    EXPECT_EQ(v, t["depths"][k]["draft_n"].get<double>()) << k;
    EXPECT_EQ(cells(lines[k + 1]).at(tine_col), web::fmt(v, 1)) << lines[k + 1];
    EXPECT_NE(html.find("<td class=\"tine\">" + web::fmt(v, 0) + "</td>"), std::string::npos) << k << ": " << v;
  }
  // Its inputs, in the note and on the chart.
  EXPECT_NE(html.find("of quick (record " + std::to_string(record) + "): c = 12.5 kPa, &phi; = 30.5&deg; (at the peaks; once "
                      "failed, from the residuals: <span class=\"tine-residual\">c = 0.7 kPa, &phi; = 30.5&deg;</span>"),
            std::string::npos);
  // The depth trend in the file is the API's.
  EXPECT_NE(html.find("<td class=\"trend-n\">" + web::fmt(sum["depth_trend"]["field"]["exponent"].get<double>(), 2) + "</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"trend-n\">" + web::fmt(sum["depth_trend"]["simulations"][0]["exponent"].get<double>(), 2) + "</td>"),
            std::string::npos);
  EXPECT_NE(html.find("tine theory (Godwin &amp; Spoor) with the DEM soil&#39;s c and phi (c 12.5 kPa, phi 30.5 deg)"),
            std::string::npos);
}

TEST(ReportServe, TheDaemonServesTheReportAndKeepsItsToken) {
  TempDir dir;
  {
    store::RunStore st(dir.file("s.db"));
    add_study(st, dir.path().string());
  }
  std::ofstream(dir.file("token")) << "sesame\n";
  Daemon d(furrow_exe(), {"--db", dir.file("s.db"), "--journal-dir", dir.file("j"), "--port", "0", "--token-file", dir.file("token")},
           dir.file("serve.log"));
  auto ep = d.endpoint();
  // Without the token: 401, pages included.
  EXPECT_EQ(web::http_request(ep, "GET", "/report/depth/220").status, 401);
  EXPECT_EQ(web::http_request(ep, "GET", "/api/summary").status, 401);
  ep.token = "sesame";
  const auto page = web::http_request(ep, "GET", "/report/depth/220");
  ASSERT_EQ(page.status, 200) << page.body;
  EXPECT_EQ(count_of(page.body, "<path class=\"curve\""), 4u);
  // With ?token= (what a browser sends first): a cookie, and the page again without the token;
  // links on the page never carry it.
  ep.token.reset();
  const auto q = web::http_request(ep, "GET", "/report/runs?token=sesame");
  ASSERT_EQ(q.status, 303);
  EXPECT_EQ(q.headers.at("location"), "/report/runs");
  const std::vector<std::pair<std::string, std::string>> cookie = {{"Cookie", "furrow_token=sesame"}};
  const auto runs = web::http_request(ep, "GET", "/report/runs", "", std::chrono::seconds(10), "", cookie);
  ASSERT_EQ(runs.status, 200);
  EXPECT_NE(runs.body.find("href=\"/report/depth/220\""), std::string::npos);
  EXPECT_EQ(runs.body.find("sesame"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(web::http_request(ep, "GET", "/api/summary?token=sesame").body)["depths"].size(), 3u);
  EXPECT_EQ(web::http_request(ep, "GET", "/report/depth/999", "", std::chrono::seconds(10), "", cookie).status, 404);
}
