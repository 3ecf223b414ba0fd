// Latency of the live path: from a byte's arrival at the daemon to its sample on /api/live,
// and to its commit in SQLite. Starts the real `furrow serve` with a tcp-listen source,
// plays the collector at 100 Hz over loopback (one frame per write, as the serial bridge
// delivers them), and timestamps every frame as it is sent, as its event arrives, and when a
// poll of the database first sees it.
//   build/release/bench/daemon/bench_latency [seconds=20]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/store/sqlite.hpp"
#include "furrow/web/http_client.hpp"
#include "support/daemon.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using Clock = std::chrono::steady_clock;

namespace {
void report(const char* what, std::vector<double> ms) {
  if (ms.empty()) {
    std::printf("%-34s no samples\n", what);
    return;
  }
  std::sort(ms.begin(), ms.end());
  auto q = [&](double p) { return ms[std::min(ms.size() - 1, static_cast<std::size_t>(p * double(ms.size())))]; };
  std::printf("%-34s n=%-6zu p50 %7.2f ms  p95 %7.2f ms  p99 %7.2f ms  max %7.2f ms\n", what, ms.size(), q(0.5), q(0.95),
              q(0.99), ms.back());
}
}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 20.0;
  testing::TempDir dir;
  const auto port = testing::free_tcp_port();
  // No tare window: during one, samples are held back by design until it ends.
  auto cal = decoder::Calibration::builtin_default().to_json();
  cal["tare"] = {{"mode", "none"}};
  { std::ofstream(dir.file("cal.json")) << cal.dump(); }
  testing::Daemon d(FURROW_EXE,
                    {"--source", "tcp-listen://127.0.0.1:" + std::to_string(port), "--db", dir.file("f.db"),
                     "--journal-dir", dir.file("j"), "--port", "0", "--calibration", dir.file("cal.json"), "--no-worker"},
                    dir.file("serve.log"));
  const auto run = nlohmann::json::parse(
      web::http_request(d.endpoint(), "POST", "/api/runs", R"({"depth_setpoint_mm":220,"speed_setpoint_mps":1})").body);
  const std::int64_t run_id = run["id"];

  daq::CollectorSimOptions so;
  so.duration_s = seconds;
  so.tare_s = 0;  // no tare window: samples are released as they arrive
  daq::CollectorSim sim(so, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  const std::size_t n = sim.frame_count();
  std::vector<Clock::time_point> sent(n), live(n), committed(n);
  std::vector<char> have_live(n, 0), have_commit(n, 0);
  std::atomic<bool> done{false};

  std::thread sse([&] {
    web::read_event_stream(d.endpoint(), "/api/live", [&](const std::string&, const std::string& data) {
      const auto now = Clock::now();
      const auto j = nlohmann::json::parse(data, nullptr, false);
      if (!j.is_discarded() && !j["run_id"].is_null()) {
        const auto seq = j["seq"].get<std::size_t>();
        if (seq < n) { live[seq] = now; have_live[seq] = 1; }
      }
      return !done;
    }, std::chrono::milliseconds(static_cast<long long>(seconds * 1000) + 5000));
  });
  std::thread poll([&] {
    sql::Database db(dir.file("f.db"));
    auto st = db.prepare("SELECT ifnull(max(seq), -1) FROM samples WHERE run_id = ?1");
    std::int64_t seen = -1;
    while (!done || seen + 1 < static_cast<std::int64_t>(n)) {
      st.bind(1, run_id);
      st.step();
      const std::int64_t m = st.column_int(0);
      st.reset();
      const auto now = Clock::now();
      for (std::int64_t s = seen + 1; s <= m && s < static_cast<std::int64_t>(n); ++s) {
        committed[static_cast<std::size_t>(s)] = now;
        have_commit[static_cast<std::size_t>(s)] = 1;
      }
      seen = std::max(seen, m);
      if (done && Clock::now() - sent[n - 1] > std::chrono::seconds(3)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });

  boost::asio::io_context io;
  boost::asio::ip::tcp::socket sock(io);
  for (int i = 0; i < 100; ++i) {
    boost::system::error_code ec;
    sock.connect({boost::asio::ip::make_address("127.0.0.1"), port}, ec);
    if (!ec) break;
    sock.close();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  sock.set_option(boost::asio::ip::tcp::no_delay(true));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the SSE client is subscribed
  const auto start = Clock::now();
  std::vector<std::uint8_t> frame;
  for (std::size_t i = 0; i < n; ++i) {
    frame.clear();
    sim.next(frame);
    std::this_thread::sleep_until(start + std::chrono::microseconds(static_cast<long long>(double(i) * 1e6 / so.rate_hz)));
    sent[i] = Clock::now();
    boost::asio::write(sock, boost::asio::buffer(frame));
  }
  std::this_thread::sleep_for(std::chrono::seconds(2));
  done = true;
  poll.join();
  sse.join();

  std::vector<double> live_ms, commit_ms;
  for (std::size_t i = 0; i < n; ++i) {
    if (have_live[i]) live_ms.push_back(std::chrono::duration<double, std::milli>(live[i] - sent[i]).count());
    if (have_commit[i]) commit_ms.push_back(std::chrono::duration<double, std::milli>(committed[i] - sent[i]).count());
  }
  std::printf("furrow serve latency, %zu frames at %.0f Hz over loopback TCP (%.0f s)\n", n, so.rate_hz, seconds);
  report("byte sent -> sample on /api/live", live_ms);
  report("byte sent -> sample committed", commit_ms);
  std::printf("live events: %zu of %zu samples (decimated to <= 50/s)\n", live_ms.size(), n);
  return 0;
}
