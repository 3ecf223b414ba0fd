// What the live page reads, from a real daemon on 127.0.0.1 with a real SQLite store: the open
// run's samples so far (committed and not yet committed) from /api/runs/{id}/samples, decimated
// on asking, and the link's state with an earlier error kept apart, with its time.
#include <gtest/gtest.h>

#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "daemon/daemon_helpers.hpp"
#include "furrow/common/utc_time.hpp"
#include "support/doc_blocks.hpp"

using namespace furrow;
using namespace furrow::testing;
using namespace furrow::testing::daemon_helpers;

namespace {

void send_all(boost::asio::ip::tcp::socket& sock, Collector& c, std::size_t n, std::function<bool(std::size_t)> skip) {
  c.send(n, [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); }, skip);
}

}  // namespace

TEST(LiveDaemon, SamplesRouteGivesTheOpenRunSoFarThenTheFinishedRun) {
  TempDir dir;
  const auto port = free_tcp_port();
  // Commits once a second: the route is asked right after the last frame, before it is committed.
  auto args = base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port));
  const std::string cfg = dir.file("serve.json");
  std::ofstream(cfg) << R"({"commit_interval_ms": 1000})";
  args.insert(args.end(), {"--config", cfg});
  Daemon d(F, args, dir.file("serve.log"));
  const std::int64_t id =
      api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}, {"name", "bf"}}, 201)["id"];
  const std::string path = "/api/runs/" + std::to_string(id) + "/samples";
  EXPECT_EQ(api(d, "GET", path, nullptr, 200)["sample_count"], 0);  // nothing yet

  boost::asio::io_context io;
  auto sock = connect_collector(io, port);
  Collector c(220, 10.0);
  send_all(sock, c, 150, [](std::size_t i) { return i == 120; });  // 1.5 s, one frame lost
  std::this_thread::sleep_for(100ms);                               // the last chunks arrive
  const auto status = api(d, "GET", "/api/status", nullptr, 200);
  const auto all = api(d, "GET", path + "?max_points=100000", nullptr, 200);
  EXPECT_EQ(all["sample_count"], 149);
  EXPECT_EQ(all["sample_count"], status["open_run"]["samples"]);
  ASSERT_EQ(all["points"].size(), 149u);
  EXPECT_EQ(all["step"], 1);
  if (status["open_run"]["committed"].get<int>() == 149) std::fprintf(stderr, "note: all committed before the route was asked\n");
  EXPECT_EQ(all["run"]["name"], "bf");
  EXPECT_EQ(all["run"]["state"], "open");
  EXPECT_EQ(all["columns"], json({"t_s", "top_link_n", "left_pin_n", "right_pin_n", "draft_n", "vertical_n"}));
  double last = -1;
  for (const auto& p : all["points"]) {
    ASSERT_EQ(p.size(), 6u);
    EXPECT_GT(p[0].get<double>(), last);
    last = p[0];
  }
  EXPECT_NEAR(last, 1.49, 1e-9);  // the frame lost leaves a hole, the last frame is there
  const auto& p = all["points"][140];  // in the soil: the top link pushes, the pins pull
  EXPECT_LT(p[1].get<double>(), -1000);
  EXPECT_GT(p[2].get<double>(), 1000);
  EXPECT_GT(p[3].get<double>(), 1000);
  EXPECT_GT(p[4].get<double>(), 1000);
  EXPECT_GT(p[5].get<double>(), 100);

  // Decimated on asking: at most max_points rows, the first and the last kept.
  const auto few = api(d, "GET", path + "?max_points=10", nullptr, 200);
  EXPECT_LE(few["points"].size(), 10u);
  EXPECT_GE(few["points"].size(), 9u);
  EXPECT_EQ(few["step"], 17);
  EXPECT_EQ(few["points"][0], all["points"][0]);
  EXPECT_EQ(few["points"].back(), all["points"].back());
  EXPECT_EQ(few["points"][1], all["points"][17]);
  const auto dflt = api(d, "GET", path, nullptr, 200);
  EXPECT_EQ(dflt["points"], all["points"]);  // 5 000 by default

  // docs/api.md's example has the real answer's keys.
  expect_same_shape(json::parse(doc_block("docs/api.md", "samples-example")), all, "samples");

  // Errors.
  for (const char* q : {"?max_points=1", "?max_points=abc", "?max_points=100001", "?colour=red"})
    EXPECT_TRUE(api(d, "GET", path + q, nullptr, 400)["error"].is_string()) << q;
  api(d, "GET", "/api/runs/99/samples", nullptr, 404);
  api(d, "GET", "/api/runs/x/samples", nullptr, 400);

  // Stopped: every stored sample.
  send_all(sock, c, 50, [](std::size_t) { return false; });
  wait_committed(d, 199);
  api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  const auto done = api(d, "GET", path + "?max_points=100000", nullptr, 200);
  EXPECT_EQ(done["run"]["state"], "complete");
  EXPECT_EQ(done["sample_count"], 199);
  EXPECT_EQ(done["run"]["sample_count"], 199);
  EXPECT_EQ(done["run"]["counters"]["frames_lost"], 1);
}

TEST(LiveDaemon, LinkStatusKeepsAnEarlierErrorApartWithItsTime) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  auto link = [&] { return api(d, "GET", "/api/status", nullptr, 200)["link"]; };
  EXPECT_EQ(link()["last_error_at"], nullptr);
  EXPECT_EQ(link()["last_error"], "");
  boost::asio::io_context io;
  {
    auto sock = connect_collector(io, port);
    Collector c(220, 2.0);
    send_all(sock, c, 20, [](std::size_t) { return false; });
  }  // the collector goes away
  json l;
  for (int i = 0; i < 100; ++i, std::this_thread::sleep_for(50ms))
    if ((l = link())["last_error_at"].is_string()) break;
  ASSERT_TRUE(l["last_error_at"].is_string()) << l.dump();
  EXPECT_NE(l["last_error"].get<std::string>().find("connection closed by peer"), std::string::npos) << l.dump();
  EXPECT_NE(l["state"], "up");
  const auto error_at = utc_iso8601_to_unix_us(l["last_error_at"]);

  auto sock = connect_collector(io, port);
  Collector c(220, 2.0, 3);
  send_all(sock, c, 20, [](std::size_t) { return false; });
  for (int i = 0; i < 100 && (l = link())["state"] != "up"; ++i) std::this_thread::sleep_for(50ms);
  // Up again: the error stays, with its time, before the state's.
  EXPECT_EQ(l["state"], "up");
  EXPECT_NE(l["last_error"].get<std::string>().find("connection closed by peer"), std::string::npos);
  EXPECT_EQ(utc_iso8601_to_unix_us(l["last_error_at"]), error_at);
  EXPECT_LE(error_at, utc_iso8601_to_unix_us(l["state_since"]));
  EXPECT_EQ(utc_iso8601_to_unix_us(l["state_since"]) / 1000, l["state_since_unix_us"].get<std::int64_t>() / 1000);
}
