// `furrow report` writes one self-contained HTML file; `furrow serve` serves the report pages.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include <nlohmann/json.hpp>

#include "furrow/web/http_client.hpp"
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
  // Per depth: two runs, their average, the simulation; and the ASABE nominal line of the summary chart.
  EXPECT_EQ(count_of(html, "<path class=\"curve\""), 3u * 4 + 1);
  EXPECT_NE(html.find("<td>3630</td>"), std::string::npos);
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

TEST(ReportServe, TheDaemonServesTheReportAndKeepsItsToken) {
  TempDir dir;
  {
    store::RunStore st(dir.file("s.db"));
    add_study(st, dir.path().string());
  }
  Daemon d(furrow_exe(), {"--db", dir.file("s.db"), "--journal-dir", dir.file("j"), "--port", "0", "--token", "sesame"},
           dir.file("serve.log"));
  auto ep = d.endpoint();
  // Without the token: 401, pages included.
  EXPECT_EQ(web::http_request(ep, "GET", "/report/depth/220").status, 401);
  EXPECT_EQ(web::http_request(ep, "GET", "/api/summary").status, 401);
  ep.token = "sesame";
  const auto page = web::http_request(ep, "GET", "/report/depth/220");
  ASSERT_EQ(page.status, 200) << page.body;
  EXPECT_EQ(count_of(page.body, "<path class=\"curve\""), 4u);
  // With ?token= (what a browser sends), links on the page carry it on.
  ep.token.reset();
  const auto q = web::http_request(ep, "GET", "/report/runs?token=sesame");
  ASSERT_EQ(q.status, 200);
  EXPECT_NE(q.body.find("href=\"/report/depth/220?token=sesame\""), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(web::http_request(ep, "GET", "/api/summary?token=sesame").body)["depths"].size(), 3u);
  EXPECT_EQ(web::http_request(ep, "GET", "/report/depth/999?token=sesame").status, 404);
}
