// A real browser against a running daemon: Debian's chromium, headless, opens the depth report
// (the chart drawn, a window handle dragged and stored), the summary, the soil model's page and
// the live page fed by `furrow collector-sim` through a TCP source (the value moving), with no
// console error.
// Screenshots go to <build>/test-artifacts/web/browser/.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "furrow/web/http_client.hpp"
#include "support/chromium.hpp"
#include "support/daemon.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"
#include "web/fixtures.hpp"

using namespace furrow;
using namespace furrow::testing;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

// A shell pipeline in its own process group, ended by that group's id.
class Background {
 public:
  explicit Background(const std::string& cmd) {
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    setpgid(pid_, pid_);
  }
  ~Background() {
    if (pid_ <= 0) return;
    kill(-pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }

 private:
  pid_t pid_ = -1;
};

std::filesystem::path artifacts() { return std::filesystem::path(FURROW_ARTIFACT_DIR) / "browser"; }

json wait_for(Chromium& b, const std::string& expr, const std::function<bool(const json&)>& ok, std::chrono::seconds t) {
  const auto deadline = std::chrono::steady_clock::now() + t;
  json v;
  while (std::chrono::steady_clock::now() < deadline) {
    v = b.eval(expr);
    if (ok(v)) return v;
    std::this_thread::sleep_for(200ms);
  }
  return v;
}

}  // namespace

TEST(Browser, DepthReportAndLivePageInHeadlessChromium) {
  const std::string exe = find_chromium();
  if (exe.empty()) {
    if (std::getenv("FURROW_NO_BROWSER")) GTEST_SKIP() << "no chromium, and FURROW_NO_BROWSER is set";
    FAIL() << "chromium is not installed: bash scripts/setup.sh browser";
  }
  TempDir dir;
  Study study;
  {
    store::RunStore st(dir.file("b.db"));
    study = add_study(st, dir.path().string());
    // A soil model calibrated at 220 mm whose passes have not run: the summary is Table 1's.
    store::SoilModels(st.db()).add(make_soil_model(220, 4268, {study.runs[2], study.runs[3]}));
  }
  const auto port = free_tcp_port();
  Daemon d(furrow_exe(), {"--source", "tcp-listen://127.0.0.1:" + std::to_string(port), "--db", dir.file("b.db"),
                          "--journal-dir", dir.file("journal"), "--port", "0"},
           dir.file("serve.log"));
  const auto ep = d.endpoint();
  // A run is open while the collector simulator plays 40 s of draft at 100 Hz into the source.
  const auto started = web::http_request(ep, "POST", "/api/runs",
                                         R"({"depth_setpoint_mm": 220, "speed_setpoint_mps": 1, "tare_window_s": 0.5})");
  ASSERT_EQ(started.status, 201) << started.body;
  Background feeder(furrow_exe() + " collector-sim --depth-mm 220 --duration-s 40 --tare-s 0.5 --entry-s 0.5 --realtime | socat - TCP:127.0.0.1:" +
                    std::to_string(port) + ",retry=50,interval=0.1");

  std::filesystem::create_directories(artifacts());
  const std::string log = (artifacts() / "chromium.log").string();
  Chromium b(exe, dir.file("profile"), log);

  // ---- the depth report, over the full runs (the windows' handles are there)
  b.navigate(d.url() + "/report/depth/220?range=full");
  EXPECT_EQ(b.eval("document.title"), "Depth 220 mm - furrow");
  EXPECT_EQ(b.eval("document.querySelectorAll('#depth-chart path.curve').length"), 4);  // two runs, average, simulation
  const auto lengths = b.eval("Array.from(document.querySelectorAll('#depth-chart path.curve')).map(p => p.getAttribute('d').length)");
  for (const auto& n : lengths) EXPECT_GT(n.get<int>(), 500);
  EXPECT_EQ(b.eval("document.querySelectorAll('#depth-chart rect.window').length"), 3);
  EXPECT_GT(b.eval("document.getElementById('depth-chart').getBoundingClientRect().width").get<double>(), 600);
  EXPECT_EQ(b.eval("window.furrowErrors.length"), 0);
  b.screenshot(artifacts() / "depth-220.png");

  // Drag the end handle of the first run's window 200 px to the left; the page stores it and reloads.
  // The handle the mouse really lands on (the end handles of both runs share the right edge).
  const auto h = b.eval(
      "(() => { const h = document.querySelector('#depth-chart g.handle[data-edge=\"end\"]'); h.scrollIntoView({block: 'center'});"
      " const r = h.getBoundingClientRect(); const x = r.x + r.width / 2, y = r.y + 9;"
      " const top = document.elementFromPoint(x, y).closest('g.handle');"
      " return {x: x, y: y, run: +top.dataset.run, edge: top.dataset.edge}; })()");
  ASSERT_EQ(h["edge"], "end");
  const std::int64_t run = h["run"];
  const auto before = json::parse(web::http_request(ep, "GET", "/api/runs/" + std::to_string(run)).body);
  ASSERT_EQ(before["steady_manual"], false);
  const double x = h["x"], y = h["y"];
  b.drop_events("Page.loadEventFired");
  b.mouse("mousePressed", x, y, 1);
  for (int i = 1; i <= 10; ++i) b.mouse("mouseMoved", x - 20.0 * i, y, 1);
  b.mouse("mouseReleased", x - 200, y, 0);
  ASSERT_TRUE(b.wait_event("Page.loadEventFired", 10s)) << "the page did not reload after the drag: "
                                                        << b.eval("document.getElementById('window-status').textContent");
  const auto after = json::parse(web::http_request(ep, "GET", "/api/runs/" + std::to_string(run)).body);
  EXPECT_EQ(after["steady_manual"], true);
  EXPECT_LT(after["steady_end_s"].get<double>(), before["steady_end_s"].get<double>() - 1.0);
  EXPECT_NEAR(after["steady_start_s"].get<double>(), before["steady_start_s"].get<double>(), 0.01);
  EXPECT_NE(after["mean_draft_n"], before["mean_draft_n"]);
  EXPECT_EQ(b.eval("document.body.innerHTML.includes('set by hand')"), true);
  b.screenshot(artifacts() / "depth-220-window-moved.png");

  // ---- the study summary
  b.navigate(d.url() + "/report/summary?texture=medium");
  EXPECT_EQ(b.eval("document.querySelectorAll('#summary-chart circle.point').length"), 3);
  EXPECT_EQ(b.eval("document.querySelectorAll('#summary-chart path.area').length"), 1);
  EXPECT_EQ(b.eval("document.querySelectorAll('table.summary tr').length"), 4);
  b.screenshot(artifacts() / "summary.png");

  // ---- the soil model
  b.navigate(d.url() + "/report/soil");
  EXPECT_EQ(b.eval("document.title"), "Soil model quick-cemented-2.1e+05-5eed0001 - furrow");
  EXPECT_EQ(b.eval("document.querySelectorAll('#soil-chart .point').length"), 3);  // a point per trial
  EXPECT_EQ(b.eval("document.querySelectorAll('table.trials tr.trial').length"), 3);
  EXPECT_EQ(b.eval("document.querySelectorAll('table.soil-params tr').length"), 8);
  EXPECT_GT(b.eval("document.getElementById('soil-chart').getBoundingClientRect().width").get<double>(), 300);
  b.screenshot(artifacts() / "soil.png");

  // ---- the live page
  b.navigate(d.url() + "/report/live");
  const auto events = wait_for(b, "+document.getElementById('events').textContent", [](const json& v) { return v.get<int>() >= 20; }, 20s);
  ASSERT_GE(events.get<int>(), 20) << "no live events reached the page";
  std::set<std::string> values;
  int last_events = events;
  for (int i = 0; i < 8; ++i) {
    std::this_thread::sleep_for(250ms);
    values.insert(b.eval("document.getElementById('value').textContent").get<std::string>());
    const int e = b.eval("+document.getElementById('events').textContent");
    EXPECT_GT(e, last_events);
    last_events = e;
  }
  EXPECT_GE(values.size(), 4u) << "the live value does not move";
  EXPECT_GT(b.eval("document.getElementById('trace-draft').getAttribute('d').length").get<int>(), 200);
  EXPECT_GT(b.eval("document.getElementById('live-xticks').childNodes.length").get<int>(), 2);
  EXPECT_EQ(wait_for(b, "document.getElementById('link').textContent", [](const json& v) { return v == "up"; }, 5s), "up");
  EXPECT_EQ(b.eval("document.getElementById('frames-lost').textContent"), "0");
  EXPECT_EQ(b.eval("document.getElementById('stream').textContent"), "open");
  EXPECT_EQ(b.eval("document.getElementById('run').textContent"), started.body.substr(0, 0) + std::to_string(json::parse(started.body)["id"].get<int>()));
  const double mean = std::stod(b.eval("document.getElementById('mean').textContent").get<std::string>());
  EXPECT_GT(mean, 1000);  // the collector's 220 mm draft is about 4268 N once the tool is in
  EXPECT_EQ(b.eval("window.furrowErrors.length"), 0);
  b.screenshot(artifacts() / "live.png");

  // No console error, uncaught exception or failed load on either page.
  for (const auto& e : b.errors()) ADD_FAILURE() << e;
  EXPECT_EQ(slurp(log).find("Uncaught"), std::string::npos);
  EXPECT_TRUE(std::filesystem::file_size(artifacts() / "live.png") > 10000);
}
