// The report's endpoints over loopback, in-process: a real HttpServer with the report and
// jobs routes on a study made up in the run store (fixtures.hpp), with the soil laboratory's
// triaxial records and the tine theory they give.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "furrow/analysis/depth_trend.hpp"
#include "furrow/analysis/tine_theory.hpp"
#include "furrow/jobs/sweep.hpp"
#include "furrow/store/export.hpp"
#include "furrow/store/soil_tests.hpp"
#include "furrow/web/http_client.hpp"
#include "furrow/web/jobs_api.hpp"
#include "furrow/web/report.hpp"
#include "furrow/web/report_text.hpp"
#include "furrow/web/svg_chart.hpp"
#include "support/doc_blocks.hpp"
#include "support/h5_text.hpp"
#include "support/temp_dir.hpp"
#include "web/fixtures.hpp"

using namespace furrow;
using namespace furrow::testing;
using nlohmann::json;

namespace {

// The server on its own thread with its own connection to the database; the test writes
// through another connection.
struct ReportServer {
  TempDir dir;
  std::unique_ptr<store::RunStore> setup, served;
  boost::asio::io_context io;
  web::Router router;
  std::unique_ptr<web::HttpServer> server;
  std::thread thread;
  Study study;
  explicit ReportServer(bool with_study = true) {
    setup = std::make_unique<store::RunStore>(dir.file("r.db"));
    if (with_study) study = add_study(*setup, dir.path().string());
    served = std::make_unique<store::RunStore>(dir.file("r.db"));
    web::add_report_routes(router, *served);
    web::add_jobs_routes(router, *served);
    server = std::make_unique<web::HttpServer>(io, "127.0.0.1", 0, router);
    thread = std::thread([this] { io.run(); });
  }
  ~ReportServer() {
    io.stop();
    thread.join();
  }
  web::ClientResponse get(const std::string& target, const std::string& method = "GET", const std::string& body = "") {
    return web::http_request(web::Endpoint::parse(server->url()), method, target, body);
  }
  json api(const std::string& target, int want, const std::string& method = "GET", const std::string& body = "") {
    const auto r = get(target, method, body);
    EXPECT_EQ(r.status, want) << method << " " << target << ": " << r.body;
    EXPECT_EQ(r.content_type, "application/json") << target;
    return json::parse(r.body);
  }
};

// Same keys, recursively, as the documented example; arrays are compared by their first
// element.
void expect_same_shape(const json& doc, const json& real, const std::string& where) {
  if (doc.is_array() && real.is_array() && !doc.empty() && !real.empty()) return expect_same_shape(doc[0], real[0], where + "[0]");
  if (!doc.is_object() || !real.is_object()) return;
  for (const auto& [k, v] : doc.items()) {
    EXPECT_TRUE(real.contains(k)) << where << "." << k << " documented but missing";
    if (real.contains(k)) expect_same_shape(v, real[k], where + "." + k);
  }
  for (const auto& [k, v] : real.items()) EXPECT_TRUE(doc.contains(k)) << where << "." << k << " returned but not documented";
}

// A request with extra header lines, answered in full (status line, headers, body).
std::string raw_get(unsigned short port, const std::string& target, const std::string& extra_headers) {
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket sock(io);
  sock.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  const std::string req = "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra_headers + "Connection: close\r\n\r\n";
  boost::asio::write(sock, boost::asio::buffer(req));
  std::string out;
  char buf[4096];
  boost::system::error_code ec;
  for (;;) {
    const auto n = sock.read_some(boost::asio::buffer(buf), ec);
    out.append(buf, n);
    if (ec) break;
  }
  return out;
}

double run_mean(store::RunStore& st, std::int64_t id) { return *st.get_run(id)->summary.mean_draft_n; }

// The CSV's cells of one row, by the header's column names.
std::map<std::string, std::string> csv_row(const std::string& csv, std::size_t row) {
  std::vector<std::vector<std::string>> lines;
  std::size_t at = 0;
  while (at < csv.size()) {
    const auto nl = csv.find('\n', at);
    const std::string line = csv.substr(at, nl - at);
    // RFC 4180: a quoted cell may hold commas, its quotes doubled.
    std::vector<std::string> cells(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char ch = line[i];
      if (quoted && ch == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += '"', ++i;
      else if (ch == '"') quoted = !quoted;
      else if (ch == ',' && !quoted) cells.emplace_back();
      else cells.back() += ch;
    }
    lines.push_back(cells);
    at = nl == std::string::npos ? csv.size() : nl + 1;
  }
  std::map<std::string, std::string> out;
  if (row + 1 >= lines.size()) return out;
  EXPECT_EQ(lines[row + 1].size(), lines[0].size()) << "row " << row;
  for (std::size_t i = 0; i < lines[0].size() && i < lines[row + 1].size(); ++i) out[lines[0][i]] = lines[row + 1][i];
  return out;
}

}  // namespace

TEST(ReportHttp, SummaryJsonIsTheStudyTable) {
  ReportServer s;
  const auto sum = s.api("/api/summary", 200);
  expect_same_shape(json::parse(doc_block("docs/api.md", "summary-example")), sum, "summary");
  ASSERT_EQ(sum["depths"].size(), 3u);
  const double depth[] = {180, 220, 260}, sim[] = {2750, 3630, 5040};
  for (int k = 0; k < 3; ++k) {
    const auto& e = sum["depths"][k];
    EXPECT_EQ(e["depth_setpoint_mm"], depth[k]);
    const double a = run_mean(*s.setup, s.study.runs[2 * k]), b = run_mean(*s.setup, s.study.runs[2 * k + 1]);
    EXPECT_EQ(e["field"]["runs"], 2);
    EXPECT_NEAR(e["field"]["mean_draft_n"].get<double>(), (a + b) / 2, 1e-6);
    EXPECT_NEAR(e["field"]["stddev_n"].get<double>(), std::abs(a - b) / std::sqrt(2.0), 1e-6);
    EXPECT_NEAR(e["field"]["min_n"].get<double>(), std::min(a, b), 1e-9);
    EXPECT_NEAR(e["field"]["max_n"].get<double>(), std::max(a, b), 1e-9);
    EXPECT_GT(e["field"]["peak_to_peak_n"].get<double>(), 0);
    EXPECT_EQ(e["simulation"]["state"], "done");
    EXPECT_EQ(e["simulation"]["job_id"], s.study.jobs[k]);
    EXPECT_EQ(e["simulation"]["mean_draft_n"], sim[k]);
    EXPECT_EQ(e["simulation"]["peak_to_peak_n"], 800.0);
    EXPECT_TRUE(e["simulation"]["error"].is_null());
    const double f = (a + b) / 2;
    EXPECT_NEAR(e["relative_error_pct"].get<double>(), 100 * std::abs(f - sim[k]) / f, 1e-9);
    // Signed: (simulated - field) / field; every simulated value of this study is below the field.
    EXPECT_NEAR(e["signed_error_pct"].get<double>(), 100 * (sim[k] - f) / f, 1e-9);
    EXPECT_LT(e["signed_error_pct"].get<double>(), 0);
    EXPECT_TRUE(e["simulation"]["soil_model_label"].is_null());  // a printed preset
  }
  // The study's own figures come out: field means within 1 % of Table 2, so the errors near
  // 2.96, 14.95 and 7.15 %.
  EXPECT_NEAR(sum["depths"][1]["field"]["mean_draft_n"].get<double>(), 4268, 43);
  EXPECT_NEAR(sum["depths"][1]["relative_error_pct"].get<double>(), 14.95, 1.0);
  // ASABE D497 with the defaults (medium, A 226, B 0, C 1.8, one tool) at 3.6 km/h: the
  // reference sheet's 3142 / 3840 / 4538 N.
  EXPECT_EQ(sum["asabe_d497"]["texture"], "medium");
  EXPECT_NEAR(sum["asabe_d497"]["f_i"].get<double>(), 0.70, 1e-12);
  EXPECT_NEAR(sum["depths"][0]["asabe_d497"]["draft_n"].get<double>(), 3142, 0.5);
  EXPECT_NEAR(sum["depths"][1]["asabe_d497"]["draft_n"].get<double>(), 3840, 0.5);
  EXPECT_NEAR(sum["depths"][2]["asabe_d497"]["draft_n"].get<double>(), 4538, 0.5);
  const double d220 = 0.70 * (226 + 1.8 * 3.6 * 3.6) * 22.0;
  EXPECT_NEAR(sum["depths"][1]["asabe_d497"]["draft_n"].get<double>(), d220, 1e-9);
  EXPECT_NEAR(sum["depths"][1]["asabe_d497"]["low_n"].get<double>(), 0.5 * d220, 1e-9);
  EXPECT_NEAR(sum["depths"][1]["asabe_d497"]["high_n"].get<double>(), 1.5 * d220, 1e-9);
  // Parameters move the band: fine texture, and the second recollection of the row.
  const auto fine = s.api("/api/summary?texture=fine", 200);
  EXPECT_NEAR(fine["depths"][1]["asabe_d497"]["draft_n"].get<double>(), 5485, 0.5);
  const auto other = s.api("/api/summary?texture=coarse&a=226&b=-1.8&c=1.2&range_pct=25&tools=2", 200);
  const double S = 3.6, want = 0.45 * (226 - 1.8 * S + 1.2 * S * S) * 2 * 26.0;
  EXPECT_NEAR(other["depths"][2]["asabe_d497"]["draft_n"].get<double>(), want, 1e-6);
  EXPECT_NEAR(other["depths"][2]["asabe_d497"]["high_n"].get<double>(), 1.25 * want, 1e-6);
  EXPECT_NEAR(s.api("/api/summary?f_i=0.5", 200)["asabe_d497"]["f_i"].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(s.api("/api/summary?texture=fine&f_i=", 200)["asabe_d497"]["f_i"].get<double>(), 1.0, 1e-12);
}

TEST(ReportHttp, SummaryCsvByQueryOrAcceptHeader) {
  ReportServer s;
  const auto r = s.get("/api/summary?format=csv");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/csv; charset=utf-8");
  EXPECT_EQ(count_of(r.body, "\n"), 4u);  // header and three depths
  const std::string header = r.body.substr(0, r.body.find('\n'));
  EXPECT_EQ(header + "\n", doc_block("docs/api.md", "summary-csv-example").substr(0, header.size() + 1));
  EXPECT_NE(r.body.find("\n220.0,1.000,2,"), std::string::npos) << r.body;
  EXPECT_NE(r.body.find(",done,quick,3630.0,800.0,"), std::string::npos) << r.body;
  // Accept: text/csv gives the same table; without it, JSON.
  const auto raw = raw_get(s.server->port(), "/api/summary", "Accept: text/csv\r\n");
  EXPECT_NE(raw.find("Content-Type: text/csv; charset=utf-8"), std::string::npos) << raw;
  EXPECT_NE(raw.find("\r\n\r\n" + r.body), std::string::npos);
  EXPECT_NE(raw_get(s.server->port(), "/api/summary", "Accept: application/json\r\n").find("Content-Type: application/json"),
            std::string::npos);
}

TEST(ReportHttp, PagesForbidEveryExternalResource) {
  ReportServer s;
  const auto raw = raw_get(s.server->port(), "/report/depth/220", "");
  EXPECT_NE(raw.find("HTTP/1.1 200"), std::string::npos);
  EXPECT_NE(raw.find("Content-Security-Policy: default-src 'none'; script-src 'unsafe-inline'"), std::string::npos) << raw.substr(0, 600);
  EXPECT_NE(raw.find("Content-Type: text/html; charset=utf-8"), std::string::npos);
}

TEST(ReportHttp, BadParametersAre400WithAJsonError) {
  ReportServer s;
  for (const char* t : {"/api/summary?texture=sandy", "/api/summary?a=abc", "/api/summary?c=1e400",
                        "/api/summary?range_pct=150", "/api/summary?tools=1.5", "/api/summary?tools=0",
                        "/api/summary?format=xml", "/api/summary?colour=red", "/api/summary?f_i=-1"}) {
    const auto j = s.api(t, 400);
    EXPECT_TRUE(j["error"].is_string()) << t;
    EXPECT_EQ(j["status"], 400) << t;
  }
  EXPECT_NE(s.api("/api/summary?texture=sandy", 400)["error"].get<std::string>().find("texture"), std::string::npos);
  s.api("/api/summary", 405, "POST");
}

TEST(ReportHttp, RunsPageListsEveryRunAndFiltersByDepth) {
  ReportServer s;
  const auto all = s.get("/report/runs");
  ASSERT_EQ(all.status, 200);
  EXPECT_EQ(all.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(count_of(all.body, "<tr><td><a href=\"/report/depth/"), 6u);
  for (auto id : s.study.runs) {
    const auto r = s.setup->get_run(id);
    EXPECT_NE(all.body.find(">" + r->info.name + "<"), std::string::npos) << r->info.name;
    EXPECT_NE(all.body.find("<td>" + web::fmt(*r->summary.mean_draft_n, 0) + "</td>"), std::string::npos);
  }
  EXPECT_NE(all.body.find("job " + std::to_string(s.study.jobs[1]) + ": done"), std::string::npos);
  EXPECT_NE(all.body.find("<td>2000</td>"), std::string::npos);  // 220 mm: duration 20 s * 100 Hz samples
  const auto d220 = s.get("/report/runs?depth_mm=220");
  ASSERT_EQ(d220.status, 200);
  EXPECT_EQ(count_of(d220.body, "<tr><td><a href=\"/report/depth/"), 2u);
  EXPECT_NE(d220.body.find(">220 mm #1<"), std::string::npos);
  EXPECT_EQ(d220.body.find(">180 mm #1<"), std::string::npos);
  const auto bad = s.get("/report/runs?depth_mm=deep");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.content_type, "text/html; charset=utf-8");
  EXPECT_NE(bad.body.find("depth_mm"), std::string::npos);
  EXPECT_EQ(s.get("/report/runs?depth=220").status, 400);
}

// `TZ` for one test: the zone 3 h east of UTC (no tzdata needed), restored after.
struct ZoneThreeHoursEast {
  std::optional<std::string> old;
  ZoneThreeHoursEast() {
    if (const char* tz = std::getenv("TZ")) old = tz;
    setenv("TZ", "XYZ-3", 1);
    tzset();
  }
  ~ZoneThreeHoursEast() {
    if (old) setenv("TZ", old->c_str(), 1);
    else unsetenv("TZ");
    tzset();
  }
};

// A stored UTC time ("2026-12-14T00:31:07.498Z") moved by `offset_s`, as "%Y-%m-%d %H:%M:%S".
std::string shifted(const std::string& iso, long offset_s) {
  std::tm tm{};
  EXPECT_EQ(std::sscanf(iso.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                        &tm.tm_sec), 6) << iso;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  const std::time_t t = timegm(&tm) + offset_s;
  std::tm out{};
  gmtime_r(&t, &out);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &out);
  return buf;
}

TEST(ReportHttp, RunsPageShowsEachStartAndOffersItsSamplesAsCsvAndHdf5) {
  ZoneThreeHoursEast zone;
  ReportServer s;
  const auto page = s.get("/report/runs");
  ASSERT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("<th class=\"l\">started</th>"), std::string::npos);
  for (auto id : s.study.runs) {
    const auto r = s.setup->get_run(id);
    // Local time shown, UTC on hover, the stored UTC time for a script.
    const std::string cell = "<time datetime=\"" + r->started_at + "\" title=\"" + shifted(r->started_at, 0) + " UTC\">" +
                             shifted(r->started_at, 3 * 3600) + " XYZ</time>";
    EXPECT_NE(page.body.find(cell), std::string::npos) << cell;
    const std::string base = "/api/runs/" + std::to_string(id) + "/export.";
    EXPECT_NE(page.body.find("<a class=\"export\" href=\"" + base + "csv\" download>CSV</a>"), std::string::npos) << id;
    EXPECT_NE(page.body.find("<a class=\"export\" href=\"" + base + "h5\" download>HDF5</a>"), std::string::npos) << id;
  }

  // The CSV download is `furrow export --format csv`, byte for byte, as an attachment.
  const auto id = s.study.runs[2];
  const auto csv = s.get("/api/runs/" + std::to_string(id) + "/export.csv");
  ASSERT_EQ(csv.status, 200) << csv.body;
  EXPECT_EQ(csv.content_type, "text/csv; charset=utf-8");
  EXPECT_EQ(csv.headers.at("content-disposition"), "attachment; filename=\"furrow-run-" + std::to_string(id) + ".csv\"");
  std::ostringstream want;
  store::export_csv(*s.setup, id, want);
  EXPECT_EQ(csv.body, want.str());
  EXPECT_EQ(count_of(csv.body, "\n"), std::size_t(s.setup->get_run(id)->summary.sample_count) + 1);

  // The HDF5 download is the export's layout (docs/export-format.md), readable as it comes.
  const auto h5 = s.get("/api/runs/" + std::to_string(id) + "/export.h5");
  ASSERT_EQ(h5.status, 200) << h5.body;
  EXPECT_EQ(h5.content_type, "application/x-hdf5");
  EXPECT_EQ(h5.headers.at("content-disposition"), "attachment; filename=\"furrow-run-" + std::to_string(id) + ".h5\"");
  ASSERT_EQ(h5.body.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
  std::ofstream(s.dir.file("got.h5"), std::ios::binary) << h5.body;
  {
    const auto run = furrow::testing::open_export(s.dir.file("got.h5")).open_group("run");
    EXPECT_EQ(run.attr_int("id"), id);
    EXPECT_EQ(furrow::testing::text_attr(run.id(), "started_at"), s.setup->get_run(id)->started_at);
    EXPECT_EQ(run.open_group("samples").read_doubles("draft_n").size(), std::size_t(s.setup->get_run(id)->summary.sample_count));
  }

  for (const char* ext : {"csv", "h5"}) {
    EXPECT_EQ(s.api(std::string("/api/runs/999/export.") + ext, 404)["error"], "no run with id 999");
    s.api(std::string("/api/runs/abc/export.") + ext, 400);
    s.api("/api/runs/" + std::to_string(id) + "/export." + ext + "?format=xml", 400);
    s.api("/api/runs/" + std::to_string(id) + "/export." + ext, 405, "POST");
  }
  s.api("/api/runs/" + std::to_string(id) + "/export.json", 404);
}

// A pass whose preset counts the steady draft from the tool's engagement ("steady_from":
// "engagement", as quick-long) says so in the depth page's window table, with the travel from
// which its window could start (the summary's engaged_travel_m).
TEST(ReportHttp, ASimulatedWindowCountedFromTheEngagementSaysSo) {
  ReportServer s;
  SimCurveSpec sc;
  sc.mean_n = 3630;
  sc.preset_json = R"({"name": "quick-long", "steady_from": "engagement"})";
  sc.summary_json = R"({"engaged_travel_m": 0.433})";
  write_sim_result(s.dir.path().string() + "/sim-220.h5", sc);
  const auto r = s.get("/report/depth/220?range=full");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_NE(r.body.find("simulation (MSER-5 once the whole tool is in, from 0.43 m of travel)"), std::string::npos);
  EXPECT_EQ(r.body.find("MSER-5 from its start"), std::string::npos);
  // The other depths' passes were written without it.
  EXPECT_NE(s.get("/report/depth/180?range=full").body.find("simulation (MSER-5 from its start)"), std::string::npos);
}

TEST(ReportHttp, DepthReportDrawsRunsAverageAndSimulation) {
  ReportServer s;
  const auto r = s.get("/report/depth/220?range=full");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto& b = r.body;
  EXPECT_NE(b.find("<svg class=\"chart\" id=\"depth-chart\""), std::string::npos);
  EXPECT_EQ(count_of(b, "<path class=\"curve\""), 4u);   // two runs, their average, the simulation
  EXPECT_EQ(count_of(b, "<rect class=\"window\""), 3u);  // the steady windows of the runs and the simulation
  EXPECT_EQ(count_of(b, "<line class=\"mean\""), 4u);    // their means and the field mean
  EXPECT_EQ(count_of(b, "<g class=\"handle\""), 4u);     // start and end of each run's window
  EXPECT_EQ(count_of(b, "<form class=\"window\""), 2u);
  EXPECT_NE(b.find("time since the tool entered the soil / s"), std::string::npos);
  EXPECT_NE(b.find("draft / N"), std::string::npos);
  EXPECT_NE(b.find("simulation (job " + std::to_string(s.study.jobs[1]) + ", quick preset)"), std::string::npos);
  EXPECT_NE(b.find("average of the 2 field runs"), std::string::npos);
  EXPECT_NE(b.find("simulation (MSER-5 from its start)"), std::string::npos);  // its preset has no steady_from
  EXPECT_EQ(b.find("once the whole tool is in"), std::string::npos);
  EXPECT_EQ(b.find("http://"), std::string::npos);
  EXPECT_EQ(b.find("https://"), std::string::npos);
  // Numbers from the full data: the table holds each run's mean over its window.
  for (int k : {2, 3}) EXPECT_NE(b.find("<td>" + web::fmt(run_mean(*s.setup, s.study.runs[k]), 0) + "</td>"), std::string::npos);
  EXPECT_NE(b.find("<td>3630</td>"), std::string::npos);
  // Against distance; 260 mm with ?axis=time explicitly.
  const auto dist = s.get("/report/depth/220?axis=distance");
  ASSERT_EQ(dist.status, 200);
  EXPECT_NE(dist.body.find("distance travelled since entry / m"), std::string::npos);
  EXPECT_EQ(s.get("/report/depth/260?axis=time").status, 200);
  EXPECT_EQ(s.get("/report/depth/220.0").status, 200);
  // Errors: plain pages.
  const auto none = s.get("/report/depth/300");
  EXPECT_EQ(none.status, 404);
  EXPECT_EQ(none.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(s.get("/report/depth/abc").status, 400);
  EXPECT_EQ(s.get("/report/depth/-5").status, 400);
  EXPECT_EQ(s.get("/report/depth/220?axis=depth").status, 400);
  EXPECT_EQ(s.get("/report/depth/220?zoom=2").status, 400);
  EXPECT_EQ(s.get("/report/depth/220?range=all").status, 400);
  EXPECT_EQ(s.get("/report/depth").status, 404);
  EXPECT_EQ(s.get("/report/depth/220/extra").status, 404);
}

TEST(ReportHttp, DepthReportByDefaultSpansTheSimulatedPass) {
  ReportServer s;
  const auto r = s.get("/report/depth/220");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto chart = r.body.substr(r.body.find("<svg class=\"chart\" id=\"depth-chart\""));
  double lo = 0, hi = 0;
  ASSERT_EQ(std::sscanf(chart.c_str() + chart.find("data-x-lo="), "data-x-lo=\"%lf\" data-x-hi=\"%lf\"", &lo, &hi), 2);
  // The fixture's pass: 0.8 s, its entry (10 % of the mean on a 0.64 s rise) at 0.064 s, so
  // -0.064 to 0.736 s since entry, with 4 % of that either side.
  EXPECT_NEAR(lo, -0.064 - 0.032, 1e-3);
  EXPECT_NEAR(hi, 0.736 + 0.032, 1e-3);
  EXPECT_EQ(count_of(chart, "<path class=\"curve\""), 4u);  // the field runs are there, cut to the range
  EXPECT_NE(chart.find("data-series=\"simulation\""), std::string::npos);
  EXPECT_NE(chart.find("field mean of the runs&#39; steady windows"), std::string::npos);
  // A handle only where its window's edge is in the range (most are further on), inside the plot.
  EXPECT_LT(count_of(chart, "<g class=\"handle\""), 4u);
  for (auto at = chart.find("<g class=\"handle\""); at != std::string::npos; at = chart.find("<g class=\"handle\"", at + 1)) {
    double x = 0;
    ASSERT_EQ(std::sscanf(chart.c_str() + chart.find("translate(", at), "translate(%lf", &x), 1);
    EXPECT_GE(x, 74.0);
    EXPECT_LE(x, 960.0 - 16.0);
  }
  EXPECT_NE(r.body.find("<a class=\"range\" href=\"/report/depth/220?range=full\">"), std::string::npos);
  EXPECT_NE(r.body.find("<a class=\"axis\" href=\"/report/depth/220?axis=distance\">"), std::string::npos);
  EXPECT_NE(r.body.find("steady window, time since entry / s"), std::string::npos);
  const auto dist = s.get("/report/depth/220?axis=distance&range=full").body;
  EXPECT_NE(dist.find("<a class=\"range\" href=\"/report/depth/220?axis=distance\">"), std::string::npos);
  EXPECT_NE(dist.find("steady window, distance since entry / m"), std::string::npos);
  // The report file: the compared range, and the full runs folded under it.
  const auto html = web::report_document(*s.setup, analysis::AsabeD497{}, web::XAxis::time);
  EXPECT_NE(html.find("id=\"depth-chart-220\""), std::string::npos);
  EXPECT_NE(html.find("<details class=\"full-runs\"><summary>The full field runs</summary>\n<svg class=\"chart\" id=\"depth-chart-220-full\""),
            std::string::npos);
}

TEST(ReportHttp, SummarySignsTheErrorAndHasNoSpreadOfOneRun) {
  ReportServer s;
  FieldCurveSpec one;
  one.depth_mm = 300;
  add_field_run(*s.setup, one);
  const auto sum = s.api("/api/summary", 200);
  const auto b = s.get("/").body;
  for (int k = 0; k < 3; ++k) {
    const double e = sum["depths"][k]["signed_error_pct"];
    EXPECT_NE(b.find("<td class=\"error\">" + web::signed_pct(e) + "</td>"), std::string::npos) << e;
    EXPECT_EQ(web::signed_pct(e).rfind("\u2212", 0), 0u);  // below the field: a minus sign
    // The chart's label beside the simulated point.
    const std::string label = web::signed_pct(e) + "</text>";
    EXPECT_NE(b.find(label), std::string::npos);
  }
  EXPECT_NE(b.find("Relative error, signed = (simulated &minus; field) / field"), std::string::npos);
  // One run at 300 mm: its spread and range are n/a, not "± 0"; one replica each: n/a too.
  const auto row = b.substr(b.find("<a href=\"/report/depth/300\">300</a>"));
  EXPECT_EQ(row.find("&plusmn; 0<"), std::string::npos);
  const std::string na = "<span class=\"na\" title=\"a spread needs two runs\">n/a</span>";
  EXPECT_NE(row.find("<td>" + web::fmt(sum["depths"][3]["field"]["mean_draft_n"].get<double>(), 0) + " &plusmn; " + na +
                     "</td><td>" + na + "</td>"),
            std::string::npos)
      << row.substr(0, 400);
  EXPECT_EQ(count_of(b, "title=\"a spread needs two replicas\">n/a</span>"), 3u);
  EXPECT_EQ(b.find("&plusmn; 0<"), std::string::npos);
}

TEST(ReportHttp, SummaryLiveAndIndexPages) {
  ReportServer s;
  for (const char* t : {"/", "/report", "/report/summary", "/report/summary?texture=coarse&range_pct=30"}) {
    const auto r = s.get(t);
    ASSERT_EQ(r.status, 200) << t;
    EXPECT_EQ(count_of(r.body, "<table class=\"summary\">"), 1u) << t;
    EXPECT_NE(r.body.find("<svg class=\"chart\" id=\"summary-chart\""), std::string::npos);
    EXPECT_EQ(count_of(r.body, "class=\"errorbar\""), 3u);       // field spread at three depths
    EXPECT_EQ(count_of(r.body, "<rect class=\"point\""), 3u);    // simulated means
    EXPECT_EQ(count_of(r.body, "<path class=\"area\""), 1u);     // the ASABE band
    EXPECT_EQ(r.body.find("http://"), std::string::npos);
  }
  EXPECT_NE(s.get("/report/summary?texture=coarse").body.find("ASABE D497 (coarse)"), std::string::npos);
  EXPECT_EQ(s.get("/report/summary?texture=loam").status, 400);
  const auto live = s.get("/report/live");
  ASSERT_EQ(live.status, 200);
  EXPECT_NE(live.body.find("new EventSource(api('/api/live'))"), std::string::npos);
  for (const char* c : {"top", "left", "right", "draft", "vertical"})
    EXPECT_NE(live.body.find(std::string("<path id=\"trace-") + c + "\" class=\"trace\""), std::string::npos) << c;
  EXPECT_NE(live.body.find("id=\"frames-lost\""), std::string::npos);
  EXPECT_EQ(live.body.find("http://"), std::string::npos);
  EXPECT_EQ(s.get("/report/nothing").status, 404);
  EXPECT_EQ(s.get("/report/summary", "POST").status, 405);
}

TEST(ReportHttp, PathTraversalServesNothing) {
  ReportServer s;
  for (const char* t : {"/report/../etc/passwd", "/report/%2e%2e/%2e%2e/etc/passwd", "/report/depth/..%2f..%2fetc",
                        "/../../etc/passwd", "/report/depth/220/..", "/api/runs/1/../../steady"}) {
    const auto r = s.get(t);
    EXPECT_TRUE(r.status == 400 || r.status == 404) << t << ": " << r.status;
    EXPECT_EQ(r.body.find("root:"), std::string::npos) << t;
  }
  EXPECT_EQ(s.get("/report/%2e%2e/%2e%2e/etc/passwd").status, 400);
}

TEST(ReportHttp, SteadyWindowSetByHandAndTheTableFollows) {
  ReportServer s;
  const auto id = s.study.runs[2];  // 220 mm #1
  const std::string path = "/api/runs/" + std::to_string(id) + "/steady";
  const double before = s.api("/api/summary", 200)["depths"][1]["field"]["mean_draft_n"];
  // The mean over exactly the samples in [5, 9] s, from the stored samples.
  std::vector<double> t, d;
  s.setup->draft_series(id, t, d);
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (t[i] >= 5.0 && t[i] <= 9.0) sum += d[i], ++n;
  ASSERT_EQ(n, 401);
  const auto r = s.api(path, 200, "POST", R"({"start_s": 5.0, "end_s": 9.0})");
  expect_same_shape(json::parse(doc_block("docs/api.md", "run-example")), r, "run");
  EXPECT_EQ(r["steady_manual"], true);
  EXPECT_EQ(r["steady_start_s"], 5.0);
  EXPECT_EQ(r["steady_end_s"], 9.0);
  EXPECT_NEAR(r["mean_draft_n"].get<double>(), sum / n, 1e-6);
  // The table follows: the field mean is the mean of the new window mean and the other run's.
  const auto after = s.api("/api/summary", 200)["depths"][1];
  const double other = run_mean(*s.setup, s.study.runs[3]);
  EXPECT_NEAR(after["field"]["mean_draft_n"].get<double>(), (sum / n + other) / 2, 1e-6);
  EXPECT_NE(after["field"]["mean_draft_n"].get<double>(), before);
  EXPECT_NEAR(s.api("/api/depths/220", 200)["field"]["mean_draft_n"].get<double>(), (sum / n + other) / 2, 1e-6);
  const auto page = s.get("/report/depth/220");
  EXPECT_NE(page.body.find("set by hand"), std::string::npos);
  // The table gives the window on the chart's axis (since the run's entry) and the entry in the
  // run's own time beside it: together the 5 to 9 s set.
  {
    const auto& b = page.body;
    const auto at = b.find("<td class=\"window\">", b.rfind("<tr>", b.find("window set by hand", b.find("<table class=\"windows\""))));
    ASSERT_NE(at, std::string::npos);
    double w0 = 0, w1 = 0, entry = 0;
    int samples = 0;
    ASSERT_EQ(std::sscanf(b.c_str() + at, "<td class=\"window\">%lf &ndash; %lf</td><td>%lf</td><td>%d</td>", &w0, &w1, &entry,
                          &samples),
              4)
        << b.substr(at, 120);
    EXPECT_NEAR(w0 + entry, 5.0, 0.011);
    EXPECT_NEAR(w1 + entry, 9.0, 0.011);
    EXPECT_EQ(samples, 401);
  }
  EXPECT_NE(s.get("/report/runs").body.find("(window by hand)"), std::string::npos);

  // Reset: DELETE, or both null.
  const auto reset = s.api(path, 200, "DELETE");
  EXPECT_EQ(reset["steady_manual"], false);
  EXPECT_NEAR(s.api("/api/summary", 200)["depths"][1]["field"]["mean_draft_n"].get<double>(), before, 1e-9);
  s.api(path, 200, "POST", R"({"start_s": 4, "end_s": 6})");
  EXPECT_EQ(s.api(path, 200, "POST", R"({"start_s": null, "end_s": null})")["steady_manual"], false);
  EXPECT_NEAR(s.api("/api/summary", 200)["depths"][1]["field"]["mean_draft_n"].get<double>(), before, 1e-9);

  // Errors.
  for (const char* body : {R"({"start_s": 9, "end_s": 5})", R"({"start_s": 5, "end_s": 5.05})", R"({"start_s": 5})",
                           R"({"start_s": 5, "end_s": null})", R"({"start_s": "5", "end_s": 9})",
                           R"({"start_s": 5, "end_s": 9, "colour": 1})", R"([5, 9])", "not json", ""}) {
    const auto e = s.api(path, 400, "POST", body);
    EXPECT_TRUE(e["error"].is_string()) << body;
  }
  EXPECT_EQ(s.api(path, 400, "POST", R"({"start_s": 40, "end_s": 50})")["error"].get<std::string>().find("holds 0 samples") !=
                std::string::npos,
            true);
  s.api("/api/runs/999/steady", 404, "POST", R"({"start_s": 5, "end_s": 9})");
  s.api("/api/runs/999/steady", 404, "DELETE");
  s.api("/api/runs/abc/steady", 400, "POST", R"({"start_s": 5, "end_s": 9})");
  s.api("/api/runs/0/steady", 400, "DELETE");
  s.api(path, 405, "GET");
  // An open run has no window to move yet.
  store::RunInfo info;
  info.name = "open";
  info.source = "test";
  info.depth_setpoint_mm = 220;
  info.speed_setpoint_mps = 1;
  info.layout = info.calibration = info.geometry = json::object();
  const auto open_id = s.setup->create_run(info, store::RunState::open);
  s.api("/api/runs/" + std::to_string(open_id) + "/steady", 409, "POST", R"({"start_s": 5, "end_s": 9})");
  // The example in docs/api.md is what the endpoint takes.
  const auto ex = json::parse(doc_block("docs/api.md", "steady-request-example"));
  EXPECT_EQ(s.api(path, 200, "POST", ex.dump())["steady_manual"], true);
}

TEST(ReportHttp, SimulationResultMissingOrStillRunning) {
  ReportServer s(false);
  FieldCurveSpec f;
  f.depth_mm = 180;
  add_field_run(*s.setup, f);
  SimCurveSpec sc;
  sc.depth_mm = 180;
  sc.mean_n = 2750;
  add_done_job(*s.setup, sc, s.dir.file("gone.h5"), false);  // done, but the file is not there
  FieldCurveSpec g;
  g.depth_mm = 260;
  add_field_run(*s.setup, g);
  jobs::JobQueue q(s.setup->db());
  jobs::SimParams p;
  p.depth_setpoint_mm = 260;
  p.speed_setpoint_mps = 1;
  const auto [jid, added] = q.enqueue(p);
  q.claim("w");
  q.heartbeat(jid, "w", 0.42);

  const auto sum = s.api("/api/summary", 200);
  ASSERT_EQ(sum["depths"].size(), 2u);
  const auto& d180 = sum["depths"][0]["simulation"];
  EXPECT_EQ(d180["mean_draft_n"], 2750.0);  // from the job's summary
  EXPECT_NE(d180["error"].get<std::string>().find("gone.h5"), std::string::npos);
  const auto& d260 = sum["depths"][1];
  EXPECT_EQ(d260["simulation"]["state"], "running");
  EXPECT_NEAR(d260["simulation"]["percent"].get<double>(), 42, 1e-9);
  EXPECT_TRUE(d260["simulation"]["mean_draft_n"].is_null());
  EXPECT_TRUE(d260["relative_error_pct"].is_null());
  const auto page = s.get("/report/depth/180");
  ASSERT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("Simulated curve not shown"), std::string::npos);
  EXPECT_EQ(count_of(page.body, "<path class=\"curve\""), 1u);  // the one run; no average of one, no simulation
  EXPECT_NE(s.get("/report/summary").body.find("running (42 %)"), std::string::npos);
  EXPECT_NE(s.get("/report/runs").body.find("running (42 %)"), std::string::npos);
}

TEST(ReportHttp, ASimulatedCurveThatDoesNotLevelOffIsMarked) {
  // Two depths; at 220 mm the simulated curve rises by 2 kN across its window (the `quick`
  // preset's curves with Table 1 do that). The fixture's files carry no levels_off attributes,
  // so the report computes them from the curve, as for result files written before them.
  ReportServer s(false);
  for (double d : {180.0, 220.0}) {
    FieldCurveSpec f;
    f.depth_mm = d;
    add_field_run(*s.setup, f);
    SimCurveSpec sc;
    sc.depth_mm = d;
    sc.rise_n = d == 220 ? 2000 : 0;
    add_done_job(*s.setup, sc, s.dir.file("sim-" + std::to_string(int(d)) + ".h5"));
  }
  const auto sum = s.api("/api/summary", 200);
  ASSERT_EQ(sum["depths"].size(), 2u);
  const auto& level = sum["depths"][0]["simulation"];
  const auto& rising = sum["depths"][1]["simulation"];
  EXPECT_EQ(level["levels_off"], true);
  EXPECT_LT(level["steady_trend_share"].get<double>(), 0.25);
  EXPECT_EQ(rising["levels_off"], false);
  // A 2 kN straight rise (variance 2000^2 / 12) under a sine of amplitude 400 (variance 400^2 / 2):
  // the line's share is about 0.81; the sine's own slope across 2.3 periods moves the fit a little.
  EXPECT_NEAR(rising["steady_trend_share"].get<double>(), 0.81, 0.06);
  EXPECT_NEAR(rising["steady_trend_n"].get<double>(), 2000, 200);
  // The relative error is still given (it is a number of the file), and the page marks both.
  EXPECT_TRUE(sum["depths"][1]["relative_error_pct"].is_number());
  const auto page = s.get("/report/summary").body;
  EXPECT_EQ(count_of(page, "does not level off: rises"), 1u);
  // On the chart the rising curve's mean is a point of its own series, beside the level one's.
  EXPECT_EQ(count_of(page, "<rect class=\"point\""), 2u);
  EXPECT_NE(page.find("simulated, does not level off"), std::string::npos);
  EXPECT_NE(page.find("The simulated curve does not level off"), std::string::npos);
  const auto csv = s.get("/api/summary?format=csv").body;
  EXPECT_EQ(csv_row(csv, 0)["sim_levels_off"], "1") << csv;  // 180 mm levels off
  EXPECT_EQ(csv_row(csv, 1)["sim_levels_off"], "0") << csv;  // 220 mm does not
  // The depth page's window table says it per curve: the field run's window (two sines and
  // noise about a level) levels off, the rising simulation does not.
  const auto depth = s.get("/report/depth/220").body;
  EXPECT_NE(depth.find("quick preset; it does not level off)"), std::string::npos);
  EXPECT_EQ(count_of(depth, "<td><b>no</b> ("), 1u) << depth;
  EXPECT_EQ(count_of(depth, "<td>yes (0."), 1u);
  EXPECT_EQ(count_of(s.get("/report/depth/180").body, "<td>yes (0."), 2u);  // the run and the level simulation
  // With every curve level, no dagger and no note.
  ReportServer plain;
  EXPECT_EQ(plain.get("/report/summary").body.find("does not level off"), std::string::npos);
}

TEST(ReportHttp, EmptyStoreStillAnswers) {
  ReportServer s(false);
  const auto sum = s.api("/api/summary", 200);
  EXPECT_TRUE(sum["depths"].empty());
  EXPECT_TRUE(sum["depth_trend"]["field"]["exponent"].is_null());
  EXPECT_EQ(sum["depth_trend"]["field"]["depths"], 0);
  EXPECT_TRUE(sum["depth_trend"]["simulations"].empty());
  EXPECT_EQ(s.get("/report/summary").body.find("class=\"trend\""), std::string::npos);
  EXPECT_EQ(s.get("/api/summary?format=csv").body.find('\n'), s.get("/api/summary?format=csv").body.size() - 1);
  EXPECT_EQ(s.get("/report/summary").status, 200);
  EXPECT_EQ(s.get("/report/runs").status, 200);
  EXPECT_EQ(s.get("/report/depth/220").status, 404);
}

namespace {

// A study with a calibrated soil: two runs at each of 180, 220 and 260 mm, a soil model trained
// at 220 mm on the field mean there, and at each depth a done job of two replicas run with it.
// The replicas' means differ from their first replica's, so a report that compared the field
// with the first bed alone would show.
struct SoilStudy {
  std::vector<std::int64_t> runs, jobs;
  store::SoilModel model;
  std::vector<std::vector<double>> replica_means = {{2790, 2870}, {4240, 4300}, {5150, 5290}};
};
SoilStudy add_soil_study(store::RunStore& st, const std::string& dir) {
  SoilStudy s;
  const double depth[] = {180, 220, 260}, field[] = {2834, 4268, 5428};
  for (int k = 0; k < 3; ++k)
    for (int rep = 1; rep <= 2; ++rep) {
      FieldCurveSpec f;
      f.depth_mm = depth[k];
      f.repeat = rep;
      f.mean_n = field[k] + (rep == 1 ? -60 : 60);
      f.duration_s = 12;
      f.seed = static_cast<unsigned>(10 * k + rep);
      s.runs.push_back(add_field_run(st, f));
    }
  const double target = (run_mean(st, s.runs[2]) + run_mean(st, s.runs[3])) / 2;
  s.model = make_soil_model(220, target, {s.runs[2], s.runs[3]});
  s.model.id = store::SoilModels(st.db()).add(s.model);
  for (int k = 0; k < 3; ++k) {
    SimCurveSpec sc;
    sc.depth_mm = depth[k];
    s.jobs.push_back(add_done_replica_job(st, sc, s.replica_means[k], dir, s.model.name));
  }
  return s;
}

double mean_of(const std::vector<double>& v) { return (v[0] + v[1]) / 2; }
double sd_of(const std::vector<double>& v) { return std::abs(v[0] - v[1]) / std::sqrt(2.0); }

}  // namespace

TEST(ReportHttp, SummaryGivesTheSoilModelsRolesAndTheReplicasMean) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  const auto sum = s.api("/api/summary", 200);
  expect_same_shape(json::parse(doc_block("docs/api.md", "summary-example")), sum, "summary");
  ASSERT_EQ(sum["depths"].size(), 3u);
  const char* roles[] = {"held-out", "training", "held-out"};
  for (int k = 0; k < 3; ++k) {
    const auto& e = sum["depths"][k];
    const auto& reps = soil.replica_means[k];
    EXPECT_EQ(e["role"], roles[k]) << k;
    EXPECT_EQ(e["simulation"]["soil_model"], soil.model.name);
    EXPECT_EQ(e["simulation"]["replicas"], 2);
    EXPECT_EQ(e["simulation"]["replica_means_n"], json(reps));
    // The simulated mean is the replicas' mean, not the first bed's, and so is the error.
    EXPECT_NEAR(e["simulation"]["mean_draft_n"].get<double>(), mean_of(reps), 1e-9);
    EXPECT_NEAR(e["simulation"]["spread_n"].get<double>(), sd_of(reps), 1e-9);
    const double f = e["field"]["mean_draft_n"];
    EXPECT_NEAR(e["relative_error_pct"].get<double>(), 100 * std::abs(f - mean_of(reps)) / f, 1e-9);
    // ... which the first bed's error would not pass (the check above is to 1e-9).
    EXPECT_GT(std::abs(e["relative_error_pct"].get<double>() - 100 * std::abs(f - reps[0]) / f), 0.05) << k;
  }
  const auto& m = sum["soil_model"];
  EXPECT_EQ(m["name"], soil.model.name);
  EXPECT_EQ(m["base_preset"], "quick");
  EXPECT_EQ(m["strength_pa"], 2.1e5);
  EXPECT_EQ(m["training_depth_mm"], 220.0);
  EXPECT_NEAR(m["target_n"].get<double>(), sum["depths"][1]["field"]["mean_draft_n"].get<double>(), 1e-9);
  EXPECT_EQ(m["converged"], true);
  ASSERT_EQ(m["trials"].size(), 3u);
  EXPECT_EQ(m["trials"][1]["strength_pa"], 1e5);
  EXPECT_EQ(m["trials"][1]["mean_n"], 3390.0);
  EXPECT_EQ(m["trials"][1]["levels_off"], false);

  // The CSV: the older columns where they were, the new ones at the end.
  const auto csv = s.get("/api/summary?format=csv").body;
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header + "\n", doc_block("docs/api.md", "summary-csv-example").substr(0, header.size() + 1));
  const std::string tail = ",sim_levels_off,sim_replicas,sim_spread_n,soil_model,role,tine_draft_n,signed_error_pct,soil_model_label";
  EXPECT_EQ(header.rfind(tail), header.size() - tail.size());
  for (int k = 0; k < 3; ++k) {
    auto row = csv_row(csv, k);
    EXPECT_EQ(row["sim_replicas"], "2");
    EXPECT_EQ(row["sim_spread_n"], web::fmt(sd_of(soil.replica_means[k]), 1));
    EXPECT_EQ(row["sim_mean_n"], web::fmt(mean_of(soil.replica_means[k]), 1));
    EXPECT_EQ(row["soil_model"], soil.model.name);
    EXPECT_EQ(row["role"], roles[k]);
    EXPECT_EQ(row["sim_levels_off"], "1");
  }
  // A study on Table 1 as printed: one replica, no spread, no model.
  ReportServer plain;
  const auto p = plain.api("/api/summary", 200);
  EXPECT_TRUE(p["soil_model"].is_null());
  EXPECT_EQ(p["depths"][0]["role"], "as printed");
  EXPECT_EQ(p["depths"][0]["simulation"]["replicas"], 1);
  EXPECT_TRUE(p["depths"][0]["simulation"]["spread_n"].is_null());
  EXPECT_TRUE(p["depths"][0]["simulation"]["soil_model"].is_null());
  auto prow = csv_row(plain.get("/api/summary?format=csv").body, 0);
  EXPECT_EQ(prow["sim_replicas"], "1");
  EXPECT_EQ(prow["sim_spread_n"], "");
  EXPECT_EQ(prow["role"], "as printed");
}

namespace {
// The depth trend as the summary fits it, from (depth_mm, draft_n) points of its JSON.
analysis::PowerLawFit trend_of(const json& points) {
  std::vector<double> d, f;
  for (const auto& p : points) d.push_back(p["depth_mm"].get<double>() / 1000), f.push_back(p["draft_n"].get<double>());
  const auto fit = analysis::fit_power_law(d, f);
  if (!fit) throw std::runtime_error("no fit");
  return *fit;
}
}  // namespace

TEST(ReportHttp, SummaryGivesTheDepthTrendOfTheFieldAndEachSimulatedSoil) {
  ReportServer s;  // Table 1 as printed (preset quick) at 180, 220, 260 mm
  {
    const auto sum = s.api("/api/summary", 200);
    expect_same_shape(json::parse(doc_block("docs/api.md", "summary-example")), sum, "summary");
    const auto& field = sum["depth_trend"]["field"];
    ASSERT_EQ(field["points"].size(), 3u);
    std::vector<double> d, f, sim;
    for (int k = 0; k < 3; ++k) {
      const auto& e = sum["depths"][k];
      EXPECT_EQ(field["points"][k]["depth_mm"], e["depth_setpoint_mm"]);
      EXPECT_EQ(field["points"][k]["draft_n"], e["field"]["mean_draft_n"]);
      d.push_back(e["depth_setpoint_mm"].get<double>() / 1000), f.push_back(e["field"]["mean_draft_n"]);
      sim.push_back(e["simulation"]["mean_draft_n"]);
    }
    // n and a from the rows' field means, by the same least squares; the study's d^1.8 or so.
    const auto want = *analysis::fit_power_law(d, f);
    EXPECT_NEAR(field["exponent"].get<double>(), want.exponent, 1e-12);
    EXPECT_NEAR(field["coefficient_n"].get<double>(), want.coefficient, 1e-9 * want.coefficient);
    EXPECT_NEAR(field["exponent_se"].get<double>(), *want.exponent_se, 1e-12);
    EXPECT_EQ(field["depths"], 3);
    EXPECT_NEAR(want.exponent, 1.78, 0.05);
    // One simulated soil: the preset as printed, over the rows' simulated means and jobs.
    const auto& sims = sum["depth_trend"]["simulations"];
    ASSERT_EQ(sims.size(), 1u);
    EXPECT_EQ(sims[0]["soil"], "quick");
    EXPECT_EQ(sims[0]["calibrated"], false);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(sims[0]["points"][k]["job_id"], s.study.jobs[k]);
      EXPECT_EQ(sims[0]["points"][k]["draft_n"], sim[k]);
    }
    EXPECT_NEAR(sims[0]["exponent"].get<double>(), analysis::fit_power_law(d, sim)->exponent, 1e-12);
    // The page's table prints both exponents.
    const auto page = s.get("/report/summary").body;
    EXPECT_EQ(count_of(page, "<table class=\"trend\">"), 1u);
    EXPECT_NE(page.find("<tr class=\"trend-field\"><td class=\"l\">field (the means of its runs)</td><td class=\"trend-n\">" +
                        web::fmt(want.exponent, 2) + "</td><td>" + web::fmt(*want.exponent_se, 2) + "</td><td>180, 220, 260</td>"),
              std::string::npos)
        << page.substr(page.find("<table class=\"trend\">"), 800);
    EXPECT_NE(page.find("simulated, preset quick as printed</td><td class=\"trend-n\">" +
                        web::fmt(sims[0]["exponent"].get<double>(), 2) + "</td>"),
              std::string::npos);
  }
  // A calibrated soil run later at the three depths: the rows show it, and the printed preset's
  // trend is still there, from its own (older) jobs, read from their files.
  const double target = s.api("/api/summary", 200)["depths"][1]["field"]["mean_draft_n"];
  auto model = make_soil_model(220, target, {s.study.runs[2], s.study.runs[3]});
  store::SoilModels(s.setup->db()).add(model);
  const double depth[] = {180, 220, 260};
  const std::vector<std::vector<double>> reps = {{3600, 3740}, {4380, 4440}, {4800, 4890}};
  std::vector<std::int64_t> model_jobs;
  for (int k = 0; k < 3; ++k) {
    SimCurveSpec sc;
    sc.depth_mm = depth[k];
    model_jobs.push_back(add_done_replica_job(*s.setup, sc, reps[k], s.dir.path().string(), model.name));
  }
  // A printed preset simulated at one depth only: a trend of one depth, no exponent.
  SimCurveSpec one;
  one.preset = "paper";
  one.mean_n = 900;
  add_done_job(*s.setup, one, s.dir.file("paper-220.h5"));
  expect_same_shape(json::parse(doc_block("docs/api.md", "summary-example")), s.api("/api/summary", 200), "summary");
  // The printed quick preset with an override at 260 mm: another simulation of the soil, its
  // own trend (of one depth), apart from the plain quick passes.
  {
    SimCurveSpec other;
    other.depth_mm = 260;
    other.mean_n = 1500;
    write_sim_result(s.dir.file("quick-override-260.h5"), other);
    jobs::JobQueue q(s.setup->db());
    jobs::SimParams p;
    p.depth_setpoint_mm = 260;
    p.speed_setpoint_mps = 1.0;
    p.preset = "quick";
    p.overrides = {{"soil_law", "cohesive"}};
    const auto id = q.enqueue(p).first;
    ASSERT_TRUE(q.claim("test-worker"));
    ASSERT_TRUE(q.complete(id, "test-worker", s.dir.file("quick-override-260.h5"), json{{"steady_mean_n", 1500.0}}));
  }
  const auto sum = s.api("/api/summary", 200);  // (its overrides are free keys: no shape to check)
  auto all_sims = sum["depth_trend"]["simulations"];
  ASSERT_EQ(all_sims.size(), 4u) << all_sims.dump(2);
  EXPECT_EQ(all_sims[0]["soil"], "quick");
  EXPECT_EQ(all_sims[0]["overrides"], json({{"soil_law", "cohesive"}}));
  EXPECT_EQ(all_sims[0]["depths"], 1);
  EXPECT_EQ(all_sims[0]["points"][0]["draft_n"], 1500.0);
  EXPECT_NE(s.get("/report/summary").body.find("simulated, preset quick as printed, overrides <code>{&quot;soil_law&quot;:&quot;"
                                               "cohesive&quot;}</code></td><td class=\"trend-n\">&ndash;</td>"),
            std::string::npos);
  all_sims.erase(0);
  const auto& sims = all_sims;
  EXPECT_EQ(sims[0]["soil"], "paper");  // newest first
  EXPECT_EQ(sims[0]["overrides"], json::object());
  EXPECT_TRUE(sims[0]["tool"].is_null());
  EXPECT_TRUE(sims[0]["exponent"].is_null());
  EXPECT_TRUE(sims[0]["exponent_se"].is_null());
  EXPECT_EQ(sims[0]["depths"], 1);
  EXPECT_EQ(sims[1]["soil"], model.name);
  EXPECT_EQ(sims[1]["calibrated"], true);
  EXPECT_EQ(sims[2]["soil"], "quick");
  // The model's: the replicas' means, as the rows (its jobs are the rows' at 180 and 260 mm).
  std::vector<double> d, m;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(sims[1]["points"][k]["job_id"], model_jobs[k]);
    EXPECT_NEAR(sims[1]["points"][k]["draft_n"].get<double>(), mean_of(reps[k]), 1e-9);
    EXPECT_EQ(sims[1]["points"][k]["levels_off"], true);
    d.push_back(depth[k] / 1000), m.push_back(mean_of(reps[k]));
  }
  EXPECT_EQ(sum["depths"][0]["simulation"]["job_id"], model_jobs[0]);
  EXPECT_NEAR(sims[1]["exponent"].get<double>(), analysis::fit_power_law(d, m)->exponent, 1e-12);
  EXPECT_NEAR(sims[1]["exponent"].get<double>(), trend_of(sims[1]["points"]).exponent, 1e-12);
  // The printed preset's: its older jobs, no longer any row's.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(sims[2]["points"][k]["job_id"], s.study.jobs[k]);
  EXPECT_NEAR(sims[2]["exponent"].get<double>(),
              analysis::fit_power_law(d, std::vector<double>{2750, 3630, 5040})->exponent, 1e-12);
  const auto page = s.get("/report/summary").body;
  EXPECT_EQ(count_of(page, "<tr class=\"trend-sim\">"), 4u);
  EXPECT_NE(page.find("simulated, soil model <span class=\"soil-label\" title=\"soil model " + web::html_escape(model.name) + "\">" +
                      web::soil_model_label(model) + "</span></td><td class=\"trend-n\">" +
                      web::fmt(sims[1]["exponent"].get<double>(), 2) + "</td>"),
            std::string::npos);
  EXPECT_NE(page.find("simulated, preset paper as printed</td><td class=\"trend-n\">&ndash;</td><td>&ndash;</td><td>220</td>"),
            std::string::npos);
  // The report document carries the same table.
  const auto html = web::report_document(*s.setup, analysis::AsabeD497{}, web::XAxis::time);
  EXPECT_NE(html.find("<td class=\"trend-n\">" + web::fmt(sum["depth_trend"]["field"]["exponent"].get<double>(), 2) + "</td>"),
            std::string::npos);
  EXPECT_EQ(count_of(html, "<tr class=\"trend-sim\">"), 4u);
}

TEST(ReportHttp, SummaryPageMarksTrainingAndHeldOutApart) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  const auto page = s.get("/report/summary");
  ASSERT_EQ(page.status, 200);
  const auto& b = page.body;
  EXPECT_EQ(count_of(b, "<a href=\"/report/soil\">held-out prediction</a>"), 2u);
  EXPECT_EQ(count_of(b, "<a href=\"/report/soil\">training</a>"), 1u);
  EXPECT_NE(b.find(web::fmt(mean_of(soil.replica_means[1]), 0) + " &plusmn; " + web::fmt(sd_of(soil.replica_means[1]), 0) +
                   " (2 replicas)"),
            std::string::npos);
  EXPECT_NE(b.find("href=\"/report/soil\""), std::string::npos);  // the summary's line, the table and the nav
  // On the chart: the training point filled, the two held-out points hollow, each with the
  // replicas' sd as a bar beside the field's three; the ASABE band kept.
  const auto chart = b.substr(b.find("<svg class=\"chart\" id=\"summary-chart\""));
  EXPECT_EQ(count_of(chart, "<rect class=\"point\""), 1u);
  EXPECT_EQ(count_of(chart, "<rect class=\"point hollow\""), 2u);
  EXPECT_EQ(count_of(chart, "class=\"errorbar\""), 6u);
  EXPECT_EQ(count_of(chart, "<path class=\"area\""), 1u);
  EXPECT_NE(chart.find("simulated, calibrated soil at its training depth"), std::string::npos);
  EXPECT_NE(chart.find("simulated, calibrated soil: held-out prediction"), std::string::npos);
}

TEST(ReportHttp, DepthPageDrawsEveryReplica) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  const auto r = s.get("/report/depth/220");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto& b = r.body;
  EXPECT_EQ(count_of(b, "<path class=\"curve\""), 5u);  // two runs, their average, two replicas
  EXPECT_NE(b.find("stroke=\"#e6a3a3\""), std::string::npos);  // the second replica, pale
  EXPECT_NE(b.find("Simulated: 2 replicas, mean <b>" + web::fmt(mean_of(soil.replica_means[1]), 0) + " N</b>, sd " +
                   web::fmt(sd_of(soil.replica_means[1]), 0) + " N"),
            std::string::npos);
  EXPECT_NE(b.find("replica 2 of 2"), std::string::npos);
  EXPECT_NE(b.find("mean of the 2 replicas (dashed)"), std::string::npos);
  // Each replica's own window mean in the table.
  for (double m : soil.replica_means[1]) EXPECT_NE(b.find("<td>" + web::fmt(m, 0) + "</td>"), std::string::npos) << m;
  EXPECT_NE(b.find("this is its training depth"), std::string::npos);
  EXPECT_NE(s.get("/report/depth/260").body.find("a held-out prediction"), std::string::npos);
  // A replica whose file is gone is named, and the rest is drawn.
  std::filesystem::remove(s.dir.file("job-180-r2.h5"));
  const auto d180 = s.get("/report/depth/180");
  ASSERT_EQ(d180.status, 200);
  EXPECT_NE(d180.body.find("Not drawn: replica 2 of 2:"), std::string::npos);
  EXPECT_EQ(count_of(d180.body, "<path class=\"curve\""), 4u);
}

TEST(ReportHttp, SoilPageShowsTheModelItsTrialsAndTable1) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  const auto r = s.get("/report/soil");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "text/html; charset=utf-8");
  const auto& b = r.body;
  EXPECT_NE(b.find("<h1>Soil model " + soil.model.name + "</h1>"), std::string::npos);
  EXPECT_NE(b.find("<b class=\"strength\">2.10 &times; 10<sup>5</sup> Pa</b>"), std::string::npos);
  EXPECT_NE(b.find("as stiff as the pair's contact"), std::string::npos);
  // Table 1's bond beside it: both stiffnesses and both strengths 1e6.
  EXPECT_EQ(count_of(b, "<td>1.00 &times; 10<sup>6</sup></td>"), 4u);
  // k / A over the bed: 4e5 N/m on bonds of radius 18 mm (largest spheres) to 6 mm (smallest).
  const double pi = 3.14159265358979323846;
  EXPECT_NE(b.find("k / A:<br>3.93 &times; 10<sup>8</sup> &ndash; 3.54 &times; 10<sup>9</sup>"),
            std::string::npos)
      << 4e5 / (pi * 0.018 * 0.018) << " " << 4e5 / (pi * 0.006 * 0.006);
  EXPECT_NE(b.find("<td>0.93</td>"), std::string::npos);  // the contact's friction
  // The trials, the chosen one marked; provenance.
  EXPECT_EQ(count_of(b, "<table class=\"trials\">"), 1u);
  EXPECT_EQ(count_of(b, "<tr class=\"trial"), 3u);
  EXPECT_EQ(count_of(b, "<tr class=\"trial chosen\">"), 1u);
  EXPECT_NE(b.find("<td>" + web::fmt(3390, 0) + " &plusmn; "), std::string::npos);
  EXPECT_NE(b.find("within 2 standard errors of the target"), std::string::npos);
  EXPECT_NE(b.find(std::to_string(soil.runs[2]) + ", " + std::to_string(soil.runs[3])), std::string::npos);
  // The chart: strength on a log axis, the target as a dashed line, a point per trial.
  const auto chart = b.substr(b.find("<svg class=\"chart\" id=\"soil-chart\""));
  EXPECT_EQ(count_of(chart, "<circle class=\"point\""), 2u);  // the two trials not chosen
  EXPECT_EQ(count_of(chart, "<rect class=\"point\""), 1u);    // the strength chosen
  EXPECT_NE(chart.find("2\u00d710\u2075"), std::string::npos);  // a tick at 2e5 Pa
  EXPECT_NE(chart.find("target: the field mean at 220 mm"), std::string::npos);
  // Where it was used: the training depth and two held-out predictions.
  EXPECT_EQ(count_of(b, "<td class=\"l\">held-out prediction</td>"), 2u);
  EXPECT_EQ(count_of(b, "<td class=\"l\">training</td>"), 1u);
  EXPECT_EQ(b.find("http://"), std::string::npos);
  // By name (its '+' percent-encoded), and the errors.
  EXPECT_EQ(s.get("/report/soil?name=quick-cemented-2.1e%2B05-5eed0001").status, 200);
  const auto unknown = s.get("/report/soil?name=nope");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_NE(unknown.body.find("no soil model named"), std::string::npos);
  EXPECT_EQ(s.get("/report/soil?strength=1").status, 400);
  EXPECT_NE(s.get("/report/runs").body.find(">Soil model</a>"), std::string::npos);  // in the nav
}

TEST(ReportHttp, SoilPageIs404WithoutAModel) {
  ReportServer s;  // Table 1 as printed: no soil model
  const auto r = s.get("/report/soil");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.content_type, "text/html; charset=utf-8");
  EXPECT_NE(r.body.find("no calibrated soil model in this store"), std::string::npos) << r.body;
  EXPECT_EQ(s.get("/report/summary").body.find("/report/soil"), std::string::npos);
  ReportServer empty(false);
  EXPECT_EQ(empty.get("/report/soil").status, 404);
}

TEST(ReportHttp, Table1BondIsThePrintedPresets) {
  // The soil page prints Table 1's bond from constants (the report does not read presets).
  std::ifstream in(source_path("simlink/presets/paper.json"));
  ASSERT_TRUE(in) << "simlink/presets/paper.json";
  const auto paper = json::parse(in);
  const auto& bond = paper["bed"]["bond"];
  EXPECT_EQ(bond["normal_stiffness_pa_per_m"].get<double>(), web::Table1Bond::normal_stiffness_pa_per_m);
  EXPECT_EQ(bond["shear_stiffness_pa_per_m"].get<double>(), web::Table1Bond::shear_stiffness_pa_per_m);
  EXPECT_EQ(bond["normal_strength_pa"].get<double>(), web::Table1Bond::normal_strength_pa);
  EXPECT_EQ(bond["shear_strength_pa"].get<double>(), web::Table1Bond::shear_strength_pa);
}

TEST(ReportHttp, ReportDocumentHoldsTheSoilModelAfterTheSummary) {
  ReportServer s(false);
  add_soil_study(*s.setup, s.dir.path().string());
  const auto html = web::report_document(*s.setup, analysis::AsabeD497{}, web::XAxis::time);
  const auto summary = html.find("<h2 id=\"summary\">"), soil = html.find("<h2 id=\"soil\">"),
             first_depth = html.find("<h2 id=\"depth-");
  ASSERT_NE(soil, std::string::npos);
  EXPECT_LT(summary, soil);
  EXPECT_LT(soil, first_depth);
  EXPECT_NE(html.find("<a href=\"#soil\">soil model</a>"), std::string::npos);
  EXPECT_EQ(count_of(html, "<tr class=\"trial"), 3u);
  EXPECT_NE(html.find("id=\"soil-chart-doc\""), std::string::npos);
  // Self-contained: every link inside the file.
  for (auto p = html.find("href=\""); p != std::string::npos; p = html.find("href=\"", p + 6))
    EXPECT_EQ(html[p + 6], '#') << html.substr(p, 60);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

// ---- the soil laboratory and the tine theory -------------------------------------------------

namespace {

// Godwin & Spoor as the summary takes it: delta 2/3 phi, gamma = density (1 - porosity) g.
double tine_draft(double c_kpa, double phi_deg, double density, double porosity, double width_m, double rake_deg,
                  double depth_mm, double speed_mps) {
  analysis::TineSoil soil;
  soil.cohesion_pa = 1e3 * c_kpa;
  soil.friction_angle_deg = phi_deg;
  soil.soil_tool_friction_angle_deg = 2.0 / 3.0 * phi_deg;
  soil.unit_weight_n_per_m3 = density * (1 - porosity) * 9.81;
  analysis::Tine tine;
  tine.width_m = width_m;
  tine.rake_deg = rake_deg;
  tine.depth_m = depth_mm / 1000;
  tine.speed_mps = speed_mps;
  return analysis::godwin_spoor_draft(soil, tine).draft_n;
}

std::string chart_of(const std::string& page, const std::string& id) {
  const auto at = page.find("<svg class=\"chart\" id=\"" + id + "\"");
  if (at == std::string::npos) return "";
  return page.substr(at, page.find("</svg>", at) - at);
}

}  // namespace

TEST(ReportHttp, SoilPageShowsTheLaboratoryRecordsBesideTheDocumentedRange) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  store::SoilTests lab(s.setup->db());
  lab.add(make_triaxial_record(soil.model.name, 12.0, 30.0));           // older: not shown
  lab.add(make_triaxial_record(soil.model.name, 24.6, 31.2, {25, 50, 100}, 0.405, 5000, 4.0));  // the model's newest
  // The base preset as printed, a record older than the residual fit (no mohr_coulomb_residual).
  auto older = make_triaxial_record("quick", 3.4, 27.5, {25, 50}, 0.398, 4000);
  older.summary.erase("mohr_coulomb_residual");
  lab.add(older);
  lab.add(make_triaxial_record("paper", 99.0, 45.0));                   // another soil
  const auto r = s.get("/report/soil");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto& b = r.body;
  EXPECT_EQ(count_of(b, "The soil in the laboratory"), 1u);
  // c and phi of each, the fit's residual, the specimens.
  EXPECT_NE(b.find("c = <b class=\"lab-c\">24.6 kPa</b>"), std::string::npos);
  EXPECT_NE(b.find("&phi; = <b class=\"lab-phi\">31.2&deg;</b>"), std::string::npos);
  EXPECT_NE(b.find("c = <b class=\"lab-c\">3.4 kPa</b>"), std::string::npos);
  EXPECT_NE(b.find("&phi; = <b class=\"lab-phi\">27.5&deg;</b>"), std::string::npos);
  EXPECT_EQ(b.find("12.0 kPa</b>"), std::string::npos);
  EXPECT_EQ(b.find("99.0 kPa"), std::string::npos);
  EXPECT_EQ(b.find("paper"), std::string::npos);
  EXPECT_EQ(count_of(b, "fit residual 0.00 kPa"), 3u);  // the model's two envelopes, the preset's one
  // Peak and residual side by side: the model's residual envelope, and what share of c it keeps.
  EXPECT_NE(b.find("c = <b class=\"lab-c-residual\">4.0 kPa</b>"), std::string::npos);
  EXPECT_NE(b.find("&phi; = <b class=\"lab-phi-residual\">31.2&deg;</b>"), std::string::npos);
  EXPECT_NE(b.find("residual c / peak c = <b class=\"lab-c-kept\">" + web::fmt(100 * 4.0 / 24.6, 0) + " %</b>"), std::string::npos);
  EXPECT_EQ(count_of(b, "class=\"lab-c-residual\""), 1u);
  EXPECT_EQ(count_of(b, "The record has no residual envelope"), 1u);  // the older record says so
  EXPECT_EQ(b.find("lab-late"), std::string::npos);  // every test peaked before its last tenth
  EXPECT_NE(b.find("5000 spheres, 8639 bonds, porosity 0.405"), std::string::npos);
  EXPECT_NE(b.find("4000 spheres, 8639 bonds, porosity 0.398"), std::string::npos);
  // The comparison table, with the documented range beside the two.
  EXPECT_NE(b.find("<td>24.6 &plusmn; 0.0</td><td>31.2</td><td class=\"residual\">4.0 &plusmn; 0.0</td>"
                   "<td class=\"residual\">31.2</td>"),
            std::string::npos);
  // Two pressures: no standard error; the older record: no residual columns.
  EXPECT_NE(b.find("<td>3.4</td><td>27.5</td><td class=\"residual\">&ndash;</td><td class=\"residual\">&ndash;</td>"),
            std::string::npos);
  EXPECT_NE(b.find("a loam or clay loam at 19 % moisture: c about 10-40 kPa, phi about 25-35 deg"), std::string::npos);
  EXPECT_NE(b.find("a measured clay at bulk density 1.55 g/cm3: c = 30 kPa, phi = 36 deg (Horn &amp; Fleige 2003)"),
            std::string::npos);
  // The peaks: three and two rows, sigma_1 = sigma_3 + q.
  EXPECT_EQ(count_of(b, "<tr class=\"lab-peak\">"), 5u);
  const double n_phi = std::pow(std::tan((45 + 31.2 / 2) * 3.14159265358979323846 / 180), 2);
  const double q50 = 50 * n_phi + 2 * 24.6 * std::sqrt(n_phi) - 50, q50_res = 50 * n_phi + 2 * 4.0 * std::sqrt(n_phi) - 50;
  EXPECT_NE(b.find("<td>50.0</td><td>" + web::fmt(q50, 1) + "</td><td>" + web::fmt(50 + q50, 1) + "</td><td>3.0</td><td>" +
                   web::fmt(q50_res, 1) + "</td>"),
            std::string::npos)
      << q50 << " " << q50_res;
  // Both charts of each: deviator against strain (a line per pressure), Mohr circles with the
  // envelope dashed.
  const auto q_model = chart_of(b, "lab-q-model"), mohr_model = chart_of(b, "lab-mohr-model");
  const auto q_base = chart_of(b, "lab-q-base"), mohr_base = chart_of(b, "lab-mohr-base");
  EXPECT_EQ(count_of(q_model, "<path class=\"curve\""), 3u);
  EXPECT_NE(q_model.find("deviator stress q / kPa"), std::string::npos);
  EXPECT_NE(q_model.find("axial strain / %"), std::string::npos);
  EXPECT_EQ(count_of(mohr_model, "<path class=\"curve\""), 5u);  // three circles and the two envelopes
  EXPECT_EQ(count_of(mohr_model, "stroke-dasharray=\"6 4\" d="), 2u);
  EXPECT_NE(mohr_model.find(">envelope: c 24.6 kPa, phi 31.2 deg"), std::string::npos);
  EXPECT_NE(mohr_model.find(">residual envelope: c 4.0 kPa, phi 31.2 deg"), std::string::npos);
  EXPECT_EQ(count_of(q_base, "<path class=\"curve\""), 2u);
  EXPECT_EQ(count_of(mohr_base, "<path class=\"curve\""), 3u);  // the older record: the peaks' envelope alone
  EXPECT_EQ(mohr_base.find("residual envelope"), std::string::npos);
  EXPECT_EQ(b.find("No triaxial test of this soil"), std::string::npos);
  EXPECT_EQ(b.find("http://"), std::string::npos);
  // The report document holds the same section, its charts named apart.
  const auto html = web::report_document(*s.setup, analysis::AsabeD497{}, web::XAxis::time);
  EXPECT_NE(html.find("id=\"lab-q-model-doc\""), std::string::npos);
  EXPECT_NE(html.find("id=\"lab-mohr-base-doc\""), std::string::npos);
  EXPECT_NE(html.find("c = <b class=\"lab-c\">24.6 kPa</b>"), std::string::npos);
}

TEST(ReportHttp, SummaryCarriesTheTineTheoryWithTheDemSoilsCAndPhi) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  store::SoilTests lab(s.setup->db());
  lab.add(make_triaxial_record("quick", 3.0, 28.0));  // the preset's: the model's own comes first
  const auto id = lab.add(make_triaxial_record(soil.model.name, 24.6, 31.2, {25, 50, 100}, 0.405, 5000, 1.5));
  const auto sum = s.api("/api/summary", 200);
  expect_same_shape(json::parse(doc_block("docs/api.md", "summary-example")), sum, "summary");
  const auto& t = sum["tine_theory"];
  ASSERT_TRUE(t.is_object()) << sum.dump(2);
  EXPECT_EQ(t["model"], "godwin-spoor");
  EXPECT_EQ(t["soil"], soil.model.name);
  EXPECT_EQ(t["cohesion_kpa"], 24.6);
  EXPECT_EQ(t["friction_angle_deg"], 31.2);
  // The record's residual envelope beside the peaks' (shown, not used by the theory).
  EXPECT_EQ(t["residual_cohesion_kpa"], 1.5);
  EXPECT_EQ(t["residual_friction_angle_deg"], 31.2);
  EXPECT_DOUBLE_EQ(t["soil_tool_friction_deg"].get<double>(), 2.0 / 3.0 * 31.2);
  // The fixture's model preset has no density and no tool: 2760 kg/m^3, a 60 mm point at 23 deg.
  EXPECT_DOUBLE_EQ(t["unit_weight_n_per_m3"].get<double>(), 2760 * (1 - 0.405) * 9.81);
  EXPECT_EQ(t["width_m"], 0.06);
  EXPECT_EQ(t["rake_deg"], 23.0);
  ASSERT_EQ(t["depths"].size(), 3u);
  const double depth[] = {180, 220, 260};
  double last = 0;
  for (int k = 0; k < 3; ++k) {
    const auto& d = t["depths"][k];
    EXPECT_EQ(d["depth_mm"], depth[k]);
    EXPECT_EQ(d["speed_mps"], 1.0);  // the field runs' set-point
    const double want = tine_draft(24.6, 31.2, 2760, 0.405, 0.06, 23, depth[k], 1.0);
    EXPECT_DOUBLE_EQ(d["draft_n"].get<double>(), want) << depth[k];
    EXPECT_DOUBLE_EQ(sum["depths"][k]["tine_draft_n"].get<double>(), want);
    EXPECT_GT(want, last) << "the draft grows with depth";
    last = want;
  }
  // The CSV: one column more, at the end.
  const auto csv = s.get("/api/summary?format=csv").body;
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header + "\n", doc_block("docs/api.md", "summary-csv-example").substr(0, header.size() + 1));
  const std::string tail = ",role,tine_draft_n,signed_error_pct,soil_model_label";
  EXPECT_EQ(header.substr(header.size() - tail.size()), tail);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(csv_row(csv, k)["tine_draft_n"], web::fmt(sum["depths"][k]["tine_draft_n"].get<double>(), 1));
  // The summary page: a third line on the chart, a column in the table, a note with the inputs.
  const auto page = s.get("/report/summary").body;
  const auto chart = chart_of(page, "summary-chart");
  EXPECT_NE(chart.find("tine theory (Godwin &amp; Spoor) with the DEM soil&#39;s c and phi (c 24.6 kPa, phi 31.2 deg)"),
            std::string::npos);
  EXPECT_EQ(count_of(chart, "<path class=\"curve\""), 2u);  // ASABE's nominal line and the theory
  EXPECT_NE(chart.find("stroke=\"#ff7f0e\""), std::string::npos);
  EXPECT_NE(page.find("<th class=\"tine\">tine theory (Godwin &amp; Spoor) / N</th>"), std::string::npos);
  EXPECT_EQ(count_of(page, "<td class=\"tine\">"), 3u);
  EXPECT_NE(page.find("<td class=\"tine\">" + web::fmt(sum["depths"][1]["tine_draft_n"].get<double>(), 0) + "</td>"),
            std::string::npos);
  EXPECT_NE(page.find("of " + soil.model.name + " (record " + std::to_string(id) + "): c = 24.6 kPa"), std::string::npos);
  EXPECT_NE(page.find("once failed, from the residuals: <span class=\"tine-residual\">c = 1.5 kPa, &phi; = 31.2&deg;</span>"),
            std::string::npos);

  // The model's preset's point and density are used when it has them.
  auto other = soil.model;
  other.name = "quick-cemented-3.0e+05-5eed0002";
  other.preset["bed"]["density_kg_per_m3"] = 2650;
  other.preset["tool"] = {{"subsoiler", {{"point_width_m", 0.05}, {"point_rake_deg", 30}}}};
  store::SoilModels(s.setup->db()).add(other);
  SimCurveSpec sc;
  sc.depth_mm = 220;
  std::filesystem::create_directories(s.dir.file("other"));
  add_done_replica_job(*s.setup, sc, {4300, 4320}, s.dir.file("other"), other.name);
  lab.add(make_triaxial_record(other.name, 20.0, 33.0, {25, 50, 100}, 0.41));
  const auto t2 = s.api("/api/summary", 200)["tine_theory"];
  ASSERT_TRUE(t2.is_object());
  EXPECT_EQ(t2["soil"], other.name);
  EXPECT_EQ(t2["width_m"], 0.05);
  EXPECT_EQ(t2["rake_deg"], 30.0);
  EXPECT_DOUBLE_EQ(t2["unit_weight_n_per_m3"].get<double>(), 2650 * (1 - 0.41) * 9.81);
  EXPECT_DOUBLE_EQ(t2["depths"][1]["draft_n"].get<double>(), tine_draft(20, 33, 2650, 0.41, 0.05, 30, 220, 1.0));
  // The soil test's job itself (depth 0, kind soiltest) is not a depth of the study.
  jobs::SimParams p;
  p.kind = jobs::JobKind::soil_test;
  p.preset = "quick";
  p.soil_model = soil.model.name;
  p.overrides = {{"test", "triaxial"}, {"spec", json::object()}};
  jobs::JobQueue(s.setup->db()).enqueue(p);
  const auto again = s.api("/api/summary", 200);
  ASSERT_EQ(again["depths"].size(), 3u) << "a soil test's job made a row: " << again["depths"].dump();
  EXPECT_TRUE(again["tine_theory"].is_object());
}

TEST(ReportHttp, TineTheoryFallsBackToThePresetAsPrinted) {
  // A model with no record of its own: its base preset's.
  {
    ReportServer s(false);
    add_soil_study(*s.setup, s.dir.path().string());
    auto older = make_triaxial_record("quick", 3.0, 28.0, {25, 50, 100}, 0.40);
    older.summary.erase("mohr_coulomb_residual");  // a record older than the residual fit
    store::SoilTests(s.setup->db()).add(older);
    const auto t = s.api("/api/summary", 200)["tine_theory"];
    ASSERT_TRUE(t.is_object());
    EXPECT_EQ(t["soil"], "quick");
    EXPECT_TRUE(t["residual_cohesion_kpa"].is_null());
    EXPECT_TRUE(t["residual_friction_angle_deg"].is_null());
    EXPECT_EQ(s.get("/report/summary").body.find("tine-residual"), std::string::npos);
    EXPECT_DOUBLE_EQ(t["depths"][2]["draft_n"].get<double>(), tine_draft(3, 28, 2760, 0.40, 0.06, 23, 260, 1.0));
  }
  // Table 1 as printed (the jobs ran `quick`): the preset's record.
  ReportServer s;
  EXPECT_TRUE(s.api("/api/summary", 200)["tine_theory"].is_null());
  store::SoilTests(s.setup->db()).add(make_triaxial_record("quick", 5.0, 29.0));
  const auto sum = s.api("/api/summary", 200);
  ASSERT_TRUE(sum["tine_theory"].is_object());
  EXPECT_EQ(sum["tine_theory"]["soil"], "quick");
  EXPECT_DOUBLE_EQ(sum["depths"][0]["tine_draft_n"].get<double>(), tine_draft(5, 29, 2760, 0.405, 0.06, 23, 180, 1.0));
  EXPECT_NE(s.get("/report/summary").body.find("tine theory (Godwin &amp; Spoor)"), std::string::npos);
}

TEST(ReportHttp, WithoutALaboratoryRecordTheCommandIsNamedAndTineTheoryIsNull) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  store::SoilTests(s.setup->db()).add(make_triaxial_record("paper", 20.0, 30.0));  // not this study's soil
  const auto b = s.get("/report/soil").body;
  EXPECT_EQ(count_of(b, "No triaxial test of this soil in the store yet"), 2u);
  const std::string db = s.dir.file("r.db");
  EXPECT_NE(b.find("<code>furrow soiltest triaxial --preset " + soil.model.preset_path + " --db " + db + " --soil " +
                   soil.model.name + "</code> makes one"),
            std::string::npos)
      << b.substr(b.find("The soil in the laboratory"), 3000);
  EXPECT_NE(b.find("<code>furrow soiltest triaxial --preset quick --db " + db + " --soil quick</code>"), std::string::npos);
  EXPECT_EQ(b.find("lab-q-"), std::string::npos);
  EXPECT_EQ(b.find("lab-mohr-"), std::string::npos);
  EXPECT_NE(b.find("Horn &amp; Fleige 2003"), std::string::npos);  // the documented range all the same
  const auto sum = s.api("/api/summary", 200);
  EXPECT_TRUE(sum["tine_theory"].is_null());
  for (const auto& e : sum["depths"]) EXPECT_TRUE(e["tine_draft_n"].is_null());
  const auto csv = s.get("/api/summary?format=csv").body;
  EXPECT_EQ(csv_row(csv, 1)["tine_draft_n"], "");
  const auto page = s.get("/report/summary").body;
  EXPECT_EQ(page.find("tine theory"), std::string::npos);
  EXPECT_EQ(page.find("class=\"tine\""), std::string::npos);
}

TEST(ReportHttp, ATriaxialRecordOfOnePressureShowsItsPeaksButNoFit) {
  ReportServer s(false);
  const auto soil = add_soil_study(*s.setup, s.dir.path().string());
  // Its one test peaks at the end of loading: its residual is not a plateau, and the page says so.
  auto rec = make_triaxial_record(soil.model.name, 24.6, 31.2, {50});
  rec.summary["tests"][0]["residual_after_peak"] = false;
  store::SoilTests(s.setup->db()).add(rec);
  const auto b = s.get("/report/soil").body;
  EXPECT_EQ(count_of(b, "<p class=\"note lab-late\">"), 1u);
  EXPECT_EQ(count_of(b, " &Dagger;</td>"), 1u);
  EXPECT_NE(b.find("One confining pressure: no Mohr-Coulomb fit"), std::string::npos);
  EXPECT_EQ(b.find("class=\"lab-c\""), std::string::npos);
  EXPECT_EQ(b.find("class=\"lab-phi\""), std::string::npos);
  EXPECT_NE(b.find("<td>&ndash; (one pressure)</td><td>&ndash;</td>"), std::string::npos);
  EXPECT_EQ(count_of(b, "<tr class=\"lab-peak\">"), 1u);
  const double n_phi = std::pow(std::tan((45 + 31.2 / 2) * 3.14159265358979323846 / 180), 2);
  const double q50 = 50 * n_phi + 2 * 24.6 * std::sqrt(n_phi) - 50;
  EXPECT_NE(b.find("<td>50.0</td><td>" + web::fmt(q50, 1) + "</td>"), std::string::npos);
  EXPECT_EQ(count_of(chart_of(b, "lab-q-model"), "<path class=\"curve\""), 1u);
  const auto mohr = chart_of(b, "lab-mohr-model");
  EXPECT_EQ(count_of(mohr, "<path class=\"curve\""), 1u);  // the circle, no envelope
  EXPECT_EQ(mohr.find("envelope"), std::string::npos);
  EXPECT_EQ(count_of(b, "No triaxial test of this soil"), 1u);  // the base preset has none
  // No c and phi: no tine theory (and no older or other record is used instead).
  EXPECT_TRUE(s.api("/api/summary", 200)["tine_theory"].is_null());
  EXPECT_EQ(s.get("/report/summary").body.find("tine theory"), std::string::npos);
}

TEST(ReportHttp, SweepGridJsonCsvAndPage) {
  ReportServer s;
  // The study's three depths at 1.0 m/s (done, with field runs) and at 1.3 m/s (queued here).
  jobs::SweepSpec spec;
  spec.depths_mm = {180, 220, 260};
  spec.speeds_mps = {1.0, 1.3};
  spec.preset = "quick";
  const auto [sweep, added] = jobs::Sweeps(s.setup->db()).add(spec, "depth and speed");
  EXPECT_EQ(added, 3);
  const json list = s.api("/api/sweeps", 200);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0]["points"], 6);
  const json g = s.api("/api/sweeps/" + std::to_string(sweep.id), 200);
  expect_same_shape(json::parse(doc_block("docs/api.md", "sweep-example")), g, "sweep");
  ASSERT_EQ(g["points"].size(), 6u);
  EXPECT_EQ(g["done"], 3);
  const double sim[] = {2750, 3630, 5040};
  for (int k = 0; k < 3; ++k) {
    const json at1 = g["points"][2 * k], at13 = g["points"][2 * k + 1];
    EXPECT_EQ(at1["depth_mm"], spec.depths_mm[std::size_t(k)]);
    EXPECT_EQ(at1["speed_mps"], 1.0);
    EXPECT_EQ(at1["job_id"], s.study.jobs[std::size_t(k)]) << "the study's job is the point's";
    EXPECT_EQ(at1["state"], "done");
    EXPECT_DOUBLE_EQ(at1["sim_mean_n"].get<double>(), sim[k]);
    // The field: the two runs' steady means at that depth and speed.
    EXPECT_EQ(at1["field_runs"], 2);
    const double want = (run_mean(*s.setup, s.study.runs[std::size_t(2 * k)]) + run_mean(*s.setup, s.study.runs[std::size_t(2 * k + 1)])) / 2;
    EXPECT_NEAR(at1["field_mean_n"].get<double>(), want, 1e-9);
    EXPECT_EQ(at13["state"], "queued");
    EXPECT_TRUE(at13["sim_mean_n"].is_null());
    EXPECT_EQ(at13["field_runs"], 0) << "no field run at 1.3 m/s";
    // ASABE D497 at each point's own depth and speed.
    const analysis::AsabeD497 asabe;
    EXPECT_NEAR(at13["asabe_n"].get<double>(), asabe.draft_n(spec.depths_mm[std::size_t(k)], 1.3), 1e-9);
  }
  const auto csv = s.get("/api/sweeps/" + std::to_string(sweep.id) + "?format=csv");
  EXPECT_EQ(csv.status, 200);
  EXPECT_EQ(csv.content_type, "text/csv; charset=utf-8");
  EXPECT_EQ(csv_row(csv.body, 2)["depth_mm"], "220");
  EXPECT_EQ(csv_row(csv.body, 2)["sim_mean_n"], "3630.0");
  EXPECT_EQ(csv_row(csv.body, 3)["state"], "queued");
  EXPECT_TRUE(csv_row(csv.body, 6).empty()) << "six rows only";
  const auto page = s.get("/report/sweep/" + std::to_string(sweep.id));
  ASSERT_EQ(page.status, 200);
  EXPECT_NE(page.body.find("depth and speed"), std::string::npos);
  EXPECT_NE(page.body.find("3 of 6 grid points simulated"), std::string::npos);
  EXPECT_NE(page.body.find("simulated at 1.00 m/s"), std::string::npos);
  EXPECT_NE(page.body.find("simulated at 1.30 m/s"), std::string::npos);
  EXPECT_NE(page.body.find("field at 1.00 m/s"), std::string::npos);
  EXPECT_EQ(page.body.find("field at 1.30 m/s"), std::string::npos) << "no field points where there are no runs";
  EXPECT_NE(page.body.find("href=\"/report/sweep/" + std::to_string(sweep.id) + "\""), std::string::npos) << "in the nav";
  EXPECT_EQ(s.get("/report/sweep/99").status, 404);
  EXPECT_EQ(s.get("/api/sweeps/99").status, 404);
  EXPECT_EQ(s.get("/api/sweeps/" + std::to_string(sweep.id) + "?format=xml").status, 400);
}
