// The live page in a real browser (Debian's chromium, headless) against a real daemon fed by a
// collector over loopback TCP: five traces with points, the header (run name, depth, repeat,
// frames lost in this run and not the daemon's, the tare, the rate, the link with the earlier
// error apart), a reload with the collector paused showing the samples already logged before
// any new one arrives, then joined by the stream without a hole or a repeat; and the start and
// stop buttons on a daemon with a token, the daemon's own error shown for a missing depth.
// Screenshots go to <build>/test-artifacts/web/browser/.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "daemon/daemon_helpers.hpp"
#include "support/chromium.hpp"
#include "support/run_command.hpp"

using namespace furrow;
using namespace furrow::testing;
using namespace furrow::testing::daemon_helpers;

namespace {

std::filesystem::path artifacts() { return std::filesystem::path(FURROW_ARTIFACT_DIR) / "browser"; }

std::string browser_or_skip() {
  const std::string exe = find_chromium();
  if (exe.empty() && !std::getenv("FURROW_NO_BROWSER")) ADD_FAILURE() << "chromium is not installed: bash scripts/setup.sh browser";
  return exe;
}

json wait_for(Chromium& b, const std::string& expr, const std::function<bool(const json&)>& ok, std::chrono::milliseconds t) {
  const auto deadline = std::chrono::steady_clock::now() + t;
  json v;
  while (std::chrono::steady_clock::now() < deadline) {
    v = b.eval(expr);
    if (ok(v)) return v;
    std::this_thread::sleep_for(100ms);
  }
  return v;
}

std::string text(Chromium& b, const std::string& id) {
  return b.eval("document.getElementById('" + id + "').textContent").get<std::string>();
}

// A collector on its own thread, sending while `go` is set, paced at its rate.
class PausableFeed {
 public:
  PausableFeed(boost::asio::ip::tcp::socket& sock, Collector& c, std::function<bool(std::size_t)> skip)
      : thread_([this, &sock, &c, skip] {
          std::size_t i = 0;
          while (!quit_) {
            if (!go_) {
              paused_ = true;
              std::this_thread::sleep_for(5ms);
              continue;
            }
            paused_ = false;
            std::size_t k = i;
            c.send(4, [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); },
                   [&](std::size_t j) { return skip(k + j); });
            i += 4;
          }
        }) {}
  ~PausableFeed() {
    quit_ = true;
    thread_.join();
  }
  void pause() {
    go_ = false;
    while (!paused_) std::this_thread::sleep_for(5ms);
  }
  void resume() { go_ = true; }

 private:
  std::atomic<bool> go_{true}, quit_{false}, paused_{false};
  std::thread thread_;
};

}  // namespace

TEST(BrowserLive, FiveTracesHeaderAndTheBackFillAfterAReload) {
  const std::string exe = browser_or_skip();
  if (exe.empty()) GTEST_SKIP() << "no chromium, and FURROW_NO_BROWSER is set";
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  boost::asio::io_context io;
  {
    // Before the run, a collector that loses 5 frames and goes away: the daemon's counters,
    // not the run's; the link's error stays as an earlier one.
    auto early = connect_collector(io, port);
    Collector c(220, 1.0, 7);
    c.send(100, [&](const std::vector<std::uint8_t>& b) { boost::asio::write(early, boost::asio::buffer(b)); },
           [](std::size_t i) { return i % 20 == 7; });
  }
  std::this_thread::sleep_for(200ms);
  const json started = api(d, "POST", "/api/runs",
                           {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"repeat", 2}, {"tare_window_s", 0.5},
                            {"name", "field trial A"}},
                           201);
  auto sock = connect_collector(io, port);
  Collector c(220, 60.0, 1);
  PausableFeed feed(sock, c, [](std::size_t i) { return i == 150 || i == 160 || i == 170; });  // 3 lost in the run

  std::filesystem::create_directories(artifacts());
  const std::string log = (artifacts() / "chromium-live.log").string();
  Chromium b(exe, dir.file("profile"), log, 1200, 1100);
  b.navigate(d.url() + "/report/live");
  const std::string traces = "Array.from(document.querySelectorAll('#live-chart path.trace')).map(p => +p.dataset.points)";
  const auto pts = wait_for(b, traces, [](const json& v) { return v.size() == 5 && v[0].get<int>() >= 150; }, 8000ms);
  ASSERT_EQ(pts.size(), 5u);
  for (const auto& n : pts) EXPECT_GE(n.get<int>(), 150) << pts.dump();
  for (const char* k : {"top", "left", "right", "draft", "vertical"})
    EXPECT_GT(b.eval(std::string("document.getElementById('trace-") + k + "').getAttribute('d').length").get<int>(), 1000) << k;
  // The header: the run, this run's frames lost (the daemon's are more), the tare, the rate.
  wait_for(b, "document.getElementById('frames-lost').textContent", [](const json& v) { return v == "3"; }, 3000ms);
  EXPECT_EQ(text(b, "run-name"), "field trial A");
  EXPECT_EQ(text(b, "run"), std::to_string(started["id"].get<int>()));
  EXPECT_EQ(text(b, "run-depth"), "220");
  EXPECT_EQ(text(b, "run-repeat"), "2");
  EXPECT_EQ(text(b, "frames-lost"), "3");
  const auto st = api(d, "GET", "/api/status", nullptr, 200);
  EXPECT_GE(st["counters"]["frames_lost"].get<int>(), 8) << st["counters"].dump();  // the daemon's lifetime total
  EXPECT_EQ(text(b, "tare"), "done (0.5 s window)");
  const double rate = std::stod(wait_for(b, "document.getElementById('rate').textContent",
                                         [](const json& v) { return v.get<std::string>() != "\u2013"; }, 6000ms)
                                    .get<std::string>());
  // Counted over 2 to 5 s of polls. The collector is paced at 100 Hz but falls behind on a loaded
  // machine (CI's two cores run two tests at once), never ahead: a rate shown as frames/s (25)
  // or doubled would still fail.
  EXPECT_GE(rate, 60);
  EXPECT_LE(rate, 125);
  EXPECT_EQ(text(b, "rate-what"), "the run's samples");
  EXPECT_NE(text(b, "elapsed").find(" s"), std::string::npos);
  // The link as it is now, the collector's earlier going away apart.
  EXPECT_EQ(text(b, "link"), "up");
  const std::string err = text(b, "link-error");
  EXPECT_EQ(err.rfind("earlier error, before ", 0), 0u) << err;
  EXPECT_NE(err.find("connection closed by peer"), std::string::npos) << err;
  EXPECT_NE(err.find("(at "), std::string::npos) << err;
  EXPECT_EQ(text(b, "stream"), "open");
  EXPECT_GT(std::stod(text(b, "mean")), 1000);
  // A channel switched off is hidden and the others stay.
  b.eval("document.querySelector('#channels input[data-channel=\"vertical\"]').click()");
  EXPECT_EQ(wait_for(b, "getComputedStyle(document.getElementById('trace-vertical')).display",
                     [](const json& v) { return v == "none"; }, 2000ms), "none");
  EXPECT_NE(b.eval("getComputedStyle(document.getElementById('trace-draft')).display"), "none");
  b.eval("document.querySelector('#channels input[data-channel=\"vertical\"]').click()");
  b.screenshot(artifacts() / "live-run.png");

  // The collector pauses; once everything is committed, a reload shows it before any new sample.
  feed.pause();
  std::this_thread::sleep_for(150ms);  // the last chunk arrives
  ASSERT_TRUE(wait_committed(d, api(d, "GET", "/api/status")["open_run"]["samples"].get<std::int64_t>()));
  const std::int64_t logged = api(d, "GET", "/api/status")["open_run"]["samples"];
  b.navigate(d.url() + "/report/live");
  const auto filled = wait_for(b, "window.furrowLive.backfilled", [](const json& v) { return !v.is_null(); }, 5000ms);
  ASSERT_FALSE(filled.is_null());
  EXPECT_EQ(filled.get<std::int64_t>(), logged);
  EXPECT_EQ(text(b, "events"), "0");  // nothing new came
  const auto after = wait_for(b, traces, [&](const json& v) { return v[0].get<std::int64_t>() == logged; }, 2000ms);
  for (const auto& n : after) EXPECT_EQ(n.get<std::int64_t>(), logged) << after.dump();
  EXPECT_EQ(text(b, "run-name"), "field trial A");
  b.screenshot(artifacts() / "live-reloaded.png");

  // The stream goes on from the last sample logged: no hole, no repeat.
  feed.resume();
  wait_for(b, "+document.getElementById('events').textContent", [](const json& v) { return v.get<int>() >= 30; }, 5000ms);
  const auto times = b.eval("window.furrowLive.times()");
  ASSERT_GT(times.size(), static_cast<std::size_t>(logged));
  double worst = 0;
  for (std::size_t i = 1; i < times.size(); ++i) {
    const double dt = times[i].get<double>() - times[i - 1].get<double>();
    EXPECT_GT(dt, 0) << "at " << i;
    worst = std::max(worst, dt);
  }
  // 0.01 s a sample in the back-fill, 0.02 s where a frame was lost and in the stream (50 events/s).
  EXPECT_LE(worst, 0.0201) << "a hole between the back-fill and the stream";
  EXPECT_GT(b.eval("window.furrowLive.joined").get<int>(), 0);
  EXPECT_EQ(b.eval("window.furrowErrors.length"), 0);
  for (const auto& e : b.errors()) ADD_FAILURE() << e;
  EXPECT_EQ(slurp(log).find("Uncaught"), std::string::npos);
}

TEST(BrowserLive, StartAndStopButtonsWithTheTokenShowTheDaemonsError) {
  const std::string exe = browser_or_skip();
  if (exe.empty()) GTEST_SKIP() << "no chromium, and FURROW_NO_BROWSER is set";
  TempDir dir;
  const std::string token = "live-page-token-0123456789";
  std::ofstream(dir.file("token")) << token << "\n";
  auto args = base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(free_tcp_port()));
  args.insert(args.end(), {"--token-file", dir.file("token")});
  Daemon d(F, args, dir.file("serve.log"));
  auto ep = d.endpoint();
  EXPECT_EQ(web::http_request(ep, "GET", "/api/status").status, 401);  // the token is needed
  ep.token = token;
  auto open_run = [&] { return json::parse(web::http_request(ep, "GET", "/api/status").body)["open_run"]; };

  std::filesystem::create_directories(artifacts());
  const std::string log = (artifacts() / "chromium-live-buttons.log").string();
  Chromium b(exe, dir.file("profile"), log);
  b.navigate(d.url() + "/report/live?token=" + token);  // the daemon's cookie, then the page without it
  EXPECT_EQ(b.eval("location.search"), "");
  auto status_text = [&](const std::string& not_this) {
    return wait_for(b, "document.getElementById('control-status').textContent",
                    [&](const json& v) { return v != not_this && v != "Starting..." && v != "Stopping..." && v != ""; }, 5000ms)
        .get<std::string>();
  };
  // No depth: the daemon's own message, and no run.
  b.eval("document.getElementById('start').click()");
  const std::string missing = status_text("");
  EXPECT_EQ(missing, "Not started: field 'depth_setpoint_mm': missing (400)");
  EXPECT_TRUE(open_run().is_null());
  // Out of range, as the CLI's start is refused by the same check.
  b.eval("document.getElementById('f-depth').value = '5000'; document.getElementById('start').click()");
  const std::string range = status_text(missing);
  EXPECT_EQ(range.rfind("Not started: field 'depth_setpoint_mm': 5000", 0), 0u) << range;
  EXPECT_NE(range.find("outside [1"), std::string::npos) << range;
  EXPECT_TRUE(open_run().is_null());

  b.eval("document.getElementById('f-depth').value = '220'; document.getElementById('f-name').value = 'from the page';"
         "document.getElementById('f-repeat').value = '3'; document.getElementById('start').click()");
  const std::string ok = status_text(range);
  const auto run = open_run();
  ASSERT_FALSE(run.is_null()) << ok;
  EXPECT_EQ(ok, "Run " + run["id"].dump() + " (from the page) started.");
  const auto row = json::parse(web::http_request(ep, "GET", "/api/runs/" + run["id"].dump()).body);
  EXPECT_EQ(row["name"], "from the page");
  EXPECT_EQ(row["repeat"], 3);
  EXPECT_EQ(row["depth_setpoint_mm"], 220.0);
  EXPECT_EQ(wait_for(b, "document.getElementById('run-name').textContent", [](const json& v) { return v == "from the page"; }, 4000ms),
            "from the page");
  EXPECT_EQ(text(b, "run-repeat"), "3");

  b.eval("document.getElementById('stop').click()");
  const std::string stopped = status_text(ok);
  EXPECT_EQ(stopped.rfind("Run " + run["id"].dump() + " (from the page) stopped: 0 samples", 0), 0u) << stopped;
  EXPECT_TRUE(open_run().is_null());
  b.eval("document.getElementById('stop').click()");
  EXPECT_EQ(status_text(stopped), "Not stopped: no run is open");
  EXPECT_EQ(b.eval("window.furrowErrors.length"), 0);
  // The browser logs the two refused starts itself; nothing else.
  for (const auto& e : b.errors())
    if (e.find("status of 400 (Bad Request) " + d.url() + "/api/runs") == std::string::npos) ADD_FAILURE() << e;
}
