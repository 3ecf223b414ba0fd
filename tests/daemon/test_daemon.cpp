// `furrow serve` for real: a collector on a pseudo-terminal, TCP and UDP on loopback, runs
// started and stopped through the HTTP API, link outages, kill -9 and recovery.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <termios.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <fstream>
#include <sstream>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"
#include "daemon/daemon_helpers.hpp"
#include "support/daemon.hpp"
#include "support/doc_blocks.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::testing;
using furrow::testing::doc_block;
using nlohmann::json;
using namespace std::chrono_literals;

using namespace furrow::testing::daemon_helpers;

TEST(Daemon, TcpRunHasEverySampleAndTheRightDraft) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  const auto run = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}}, 201);
  const std::int64_t id = run["id"];
  EXPECT_EQ(run["state"], "open");

  boost::asio::io_context io;
  auto sock = connect_collector(io, port);
  Collector c(220, 3.0);
  const auto sent = c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); },
                           [](std::size_t) { return false; });
  wait_committed(d, static_cast<std::int64_t>(sent));
  const auto stopped = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  EXPECT_EQ(stopped["state"], "complete");
  EXPECT_EQ(stopped["sample_count"].get<std::size_t>(), sent);
  EXPECT_EQ(stopped["counters"]["frames_lost"], 0);
  EXPECT_EQ(stopped["counters"]["crc_failures"], 0);
  EXPECT_EQ(stopped["tare_window_s"], 0.5);
  expect_draft_matches(dir.file("f.db"), id, c);

  // docs/api.md's examples have the shape of the real responses.
  const auto doc_run = json::parse(doc_block("docs/api.md", "run-example"));
  expect_same_shape(doc_run, stopped, "run", {"gaps"});
  const auto doc_status = json::parse(doc_block("docs/api.md", "status-example"));
  expect_same_shape(doc_status, api(d, "GET", "/api/status", nullptr, 200), "status", {"local", "peer", "open_run"});
  EXPECT_EQ(api(d, "GET", "/api/runs?depth_mm=220", nullptr, 200).size(), 1u);
  EXPECT_EQ(api(d, "GET", "/api/runs?depth_mm=180", nullptr, 200).size(), 0u);
  api(d, "GET", "/api/runs?depth_mm=deep", nullptr, 400);

  // The finished run queued the simulation at its depth; the depth view links them.
  const auto jobs = api(d, "GET", "/api/jobs", nullptr, 200);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0]["params"]["depth_setpoint_mm"], 220.0);
  EXPECT_EQ(jobs[0]["state"], "queued");
  const auto depth = api(d, "GET", "/api/depths/220", nullptr, 200);
  EXPECT_EQ(depth["runs"].size(), 1u);
  EXPECT_NEAR(depth["field"]["mean_draft_n"].get<double>(), stopped["mean_draft_n"].get<double>(), 1e-9);
  EXPECT_EQ(depth["simulation"]["id"], jobs[0]["id"]);
  api(d, "GET", "/api/depths/300", nullptr, 404);
  api(d, "GET", "/api/depths/deep", nullptr, 400);
  api(d, "GET", "/api/jobs/77", nullptr, 404);
  const std::string job_id = jobs[0]["id"].dump();
  EXPECT_EQ(api(d, "POST", "/api/jobs/" + job_id + "/cancel", nullptr, 200)["state"], "cancelled");
  api(d, "POST", "/api/jobs/" + job_id + "/cancel", nullptr, 409);

  // A second stop, an unknown run, a bad body.
  api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 409);
  api(d, "POST", "/api/runs/999/stop", nullptr, 404);
  api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}}, 400);
  api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1}, {"colour", "red"}}, 400);
  api(d, "GET", "/api/runs/abc", nullptr, 400);
  api(d, "GET", "/api/nothing", nullptr, 404);
}

TEST(Daemon, UdpDatagramsWithInjectedFaultsCountedAsInjected) {
  TempDir dir;
  const auto port = free_udp_port();
  Daemon d(F, base_args(dir, "udp://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  const std::int64_t id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 180}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  Collector c(180, 3.0, 9);
  // Rebuild the simulator with faults; the tare is the calibration file's (2 s window).
  c.opts.noise_bursts = 6;
  c.opts.crc_errors = 5;
  c.opts.drops = 4;
  c.opts.duplicates = 3;
  c.opts.tare_s = 2.0;
  c.sim = std::make_unique<daq::CollectorSim>(c.opts, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::v4());
  const boost::asio::ip::udp::endpoint to(boost::asio::ip::make_address("127.0.0.1"), port);
  std::this_thread::sleep_for(300ms);
  c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) { sock.send_to(boost::asio::buffer(b), to); },
         [](std::size_t) { return false; });
  const auto truth = c.sim->truth();
  wait_committed(d, truth["samples_delivered"].get<std::int64_t>());
  const auto r = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  for (const char* k : {"samples", "crc_failures", "bytes_skipped", "frames_lost", "duplicates"})
    EXPECT_EQ(r["counters"][k], truth["expected_counters"][k]) << k;
}

namespace {
// A pseudo-terminal pair with stable names, made by socat: the daemon opens `a`, the
// collector writes `b`. Killing socat is the USB bridge being pulled out.
struct PtyPair {
  std::string a, b;
  pid_t pid = -1;
  PtyPair(const TempDir& dir) : a(dir.file("ttyDAQ")), b(dir.file("ttyCOLLECTOR")) { start(); }
  void start() {
    pid = fork();
    if (pid == 0) {
      const std::string l1 = "pty,raw,echo=0,link=" + a, l2 = "pty,raw,echo=0,link=" + b;
      execlp("socat", "socat", l1.c_str(), l2.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    for (int i = 0; i < 100 && !(std::filesystem::exists(a) && std::filesystem::exists(b)); ++i)
      std::this_thread::sleep_for(20ms);
  }
  void kill_it() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
      pid = -1;
    }
    for (int i = 0; i < 50 && std::filesystem::exists(a); ++i) std::this_thread::sleep_for(20ms);
  }
  ~PtyPair() { kill_it(); }
  int open_writer() const {
    const int fd = open(b.c_str(), O_WRONLY | O_NOCTTY);
    if (fd >= 0) {
      termios t{};
      tcgetattr(fd, &t);
      cfmakeraw(&t);
      tcsetattr(fd, TCSANOW, &t);
    }
    return fd;
  }
};
}  // namespace

TEST(Daemon, SerialPtyWithCollectorSimAt100Hz) {
  TempDir dir;
  PtyPair pty(dir);
  ASSERT_TRUE(std::filesystem::exists(pty.a)) << "socat did not make the pty pair";
  Daemon d(F, base_args(dir, "serial://" + pty.a + "?baud=115200"), dir.file("serve.log"));
  // Wait for the source to open the device.
  for (int i = 0; i < 50 && api(d, "GET", "/api/status")["link"]["state"] != "up"; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_EQ(api(d, "GET", "/api/status")["link"]["state"], "up");
  const std::int64_t id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 260}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  // The real simulator binary, paced at 100 Hz, writing into the other end.
  const std::string cmd = F + " collector-sim --depth-mm 260 --duration-s 3 --tare-s 0.5 --entry-s 0.5 --realtime --out " + pty.b;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  wait_committed(d, 300);
  const auto r = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  EXPECT_EQ(r["sample_count"], 300);
  EXPECT_EQ(r["counters"]["frames_lost"], 0);
  EXPECT_EQ(r["counters"]["bytes_skipped"], 0);
}

TEST(Daemon, PtyClosedAndReopenedMidRunRecordsAGap) {
  TempDir dir;
  PtyPair pty(dir);
  Daemon d(F, base_args(dir, "serial://" + pty.a) , dir.file("serve.log"));
  for (int i = 0; i < 50 && api(d, "GET", "/api/status")["link"]["state"] != "up"; ++i) std::this_thread::sleep_for(100ms);
  const std::int64_t id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  Collector c(220, 6.0);
  int fd = pty.open_writer();
  ASSERT_GE(fd, 0);
  // Frames 150..249 fall in the outage: the collector keeps numbering them, nobody hears them.
  std::size_t i_written = 0;
  auto write = [&](const std::vector<std::uint8_t>& b) {
    if (fd >= 0) (void)!::write(fd, b.data(), b.size());
  };
  const auto sent = c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) {
    ++i_written;
    if (i_written == 150 / 4) {  // unplug
      close(fd);
      fd = -1;
      pty.kill_it();
    }
    if (i_written == 250 / 4) {  // plug back in
      pty.start();
      for (int k = 0; k < 100; ++k) {  // wait for the daemon to reopen it
        if (api(d, "GET", "/api/status")["link"]["state"] == "up") break;
        std::this_thread::sleep_for(20ms);
      }
      fd = pty.open_writer();
    }
    write(b);
  }, [](std::size_t) { return false; });
  (void)sent;
  std::this_thread::sleep_for(800ms);
  const auto r = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  if (fd >= 0) close(fd);
  EXPECT_EQ(r["state"], "complete");
  ASSERT_GE(r["gaps"].size(), 1u) << r.dump(2);
  const auto& g = r["gaps"][0];
  EXPECT_GT(g["duration_s"].get<double>(), 0.5);
  EXPECT_GT(g["frames_lost"].get<int>(), 50);
  EXPECT_EQ(r["counters"]["frames_lost"], g["frames_lost"]);
  EXPECT_NE(g["reason"].get<std::string>().find("link down"), std::string::npos) << g.dump();
  // Before and after the outage, every frame that was written arrived.
  EXPECT_EQ(r["sample_count"].get<int>() + r["counters"]["frames_lost"].get<int>(), 600);
  EXPECT_GE(api(d, "GET", "/api/status")["link"]["reconnects"].get<int>(), 1);
}

TEST(Daemon, KillNineMidRunThenRestartRecoversFromJournal) {
  TempDir dir;
  const auto port = free_tcp_port();
  const auto args = base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port));
  std::int64_t id = 0;
  std::size_t sent = 0;
  {
    Daemon d(F, args, dir.file("serve.log"));
    id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}}, 201)["id"];
    boost::asio::io_context io;
    auto sock = connect_collector(io, port);
    Collector c(220, 3.0);
    sent = c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); },
                  [](std::size_t) { return false; });
    std::this_thread::sleep_for(200ms);
    const int status = d.stop(SIGKILL);  // power cut: no chance to commit or flush
    EXPECT_TRUE(WIFSIGNALED(status));
  }
  {
    store::RunStore st(dir.file("f.db"));
    EXPECT_EQ(st.get_run(id)->state, "open") << "the crash left the run open";
  }
  Daemon d(F, args, dir.file("serve2.log"));
  const auto r = api(d, "GET", "/api/runs/" + std::to_string(id), nullptr, 200);
  EXPECT_EQ(r["state"], "interrupted");
  // At most one journal flush interval (1 s = 100 samples) may be lost; data older than that
  // must be there.
  EXPECT_GE(r["sample_count"].get<std::size_t>() + 100, sent);
  EXPECT_LE(r["sample_count"].get<std::size_t>(), sent);
  EXPECT_FALSE(api(d, "GET", "/api/status")["recovered"].empty());
  // The daemon carries on: a new run can start.
  api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 180}, {"speed_setpoint_mps", 1.0}}, 201);
}

TEST(Daemon, RedecodeWithAnotherCalibration) {
  TempDir dir;
  const auto port = free_tcp_port();
  std::int64_t id = 0;
  {
    Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
    id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}}, 201)["id"];
    boost::asio::io_context io;
    auto sock = connect_collector(io, port);
    Collector c(220, 2.0);
    const auto sent = c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); },
                             [](std::size_t) { return false; });
    wait_committed(d, static_cast<std::int64_t>(sent));
    api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  }
  double before;
  {
    store::RunStore st(dir.file("f.db"));
    before = *st.get_run(id)->summary.mean_draft_n;
  }
  // Every sensor was calibrated at half its true sensitivity: doubling newtons per count
  // doubles every force and the draft (the tare zero is unchanged).
  auto cal = decoder::Calibration::builtin_default().to_json();
  for (auto& ch : cal["channels"]) ch["newtons_per_count"] = ch["newtons_per_count"].get<double>() * 2;
  { std::ofstream(dir.file("cal2.json")) << cal.dump(); }
  TempDir scratch;
  const std::string cmd = F + " redecode " + std::to_string(id) + " --db " + dir.file("f.db") + " --calibration " +
                          dir.file("cal2.json") + " > " + scratch.file("out.json");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  store::RunStore st(dir.file("f.db"));
  const auto after = st.get_run(id);
  EXPECT_NEAR(*after->summary.mean_draft_n, 2 * before, 1e-9 * std::abs(before));
  EXPECT_EQ(after->state, "complete");
}

TEST(Daemon, MissingSerialDeviceIsReportedAndTheApiStillAnswers) {
  TempDir dir;
  Daemon d(F, base_args(dir, "serial:///dev/ttyFURROW-NOPE?baud=9600"), dir.file("serve.log"));
  json st;
  for (int i = 0; i < 50; ++i) {
    st = api(d, "GET", "/api/status", nullptr, 200);
    if (st["link"]["state"] == "down" && !st["link"]["last_error"].get<std::string>().empty()) break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(st["link"]["state"], "down");
  EXPECT_NE(st["link"]["last_error"].get<std::string>().find("/dev/ttyFURROW-NOPE"), std::string::npos) << st.dump();
  // A run can still be started and stopped; it simply holds no samples.
  const std::int64_t id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  EXPECT_EQ(api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200)["sample_count"], 0);
}

TEST(Daemon, OperatorCommandsRunStartStopStatusAndTail) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  TempDir out;
  auto sh = [&](const std::string& cmd) {
    const std::string file = out.file("o.txt");
    const int rc = std::system((cmd + " > " + file + " 2>&1").c_str());
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return std::make_pair(WEXITSTATUS(rc), ss.str());
  };
  const std::string url = " --url " + d.url();
  auto [rc, id] = sh(F + " run" + url + " start --depth-mm 180 --speed-mps 1 --repeat 2 --tare-s 0.5");
  ASSERT_EQ(rc, 0) << id;
  // The collector-sim binary feeds the TCP source while `furrow tail` reads the live stream.
  std::thread feeder([&] {
    sh("sleep 0.3; " + F + " collector-sim --duration-s 3 --tare-s 0.5 --entry-s 0.5 --realtime --depth-mm 180 | socat - TCP:127.0.0.1:" +
       std::to_string(port));
  });
  auto [trc, tail] = sh(F + " tail" + url + " --count 20 --duration-s 10");
  auto [jrc, tail_json] = sh(F + " tail" + url + " --json --count 1 --duration-s 10");
  feeder.join();
  ASSERT_EQ(jrc, 0) << tail_json;
  const std::string doc_live = doc_block("docs/api.md", "live-example");
  expect_same_shape(json::parse(doc_live.substr(doc_live.find("data: ") + 6)), json::parse(tail_json), "live");
  EXPECT_EQ(trc, 0) << tail;
  EXPECT_GE(std::count(tail.begin(), tail.end(), '\n'), 21) << tail;  // header + 20 samples
  // --json: the daemon's answers as they are (plain text is tests/daemon/test_run_cli.cpp's).
  auto [src, status] = sh(F + " run" + url + " status --json");
  EXPECT_EQ(src, 0);
  EXPECT_EQ(json::parse(status)["open_run"]["id"].get<int>(), std::stoi(id));
  auto [prc, stopped] = sh(F + " run" + url + " --json stop");
  ASSERT_EQ(prc, 0) << stopped;
  const auto r = json::parse(stopped);
  EXPECT_EQ(r["repeat"], 2);
  EXPECT_GT(r["sample_count"].get<int>(), 250);
  auto [erc, err] = sh(F + " run" + url + " stop");
  EXPECT_NE(erc, 0);
  EXPECT_NE(err.find("no run is open"), std::string::npos) << err;
}
