#pragma once
// What the daemon tests share: the API call, a paced collector on any link, waiting for
// commits, the draft check against the simulator's truth, and the documented-shape check.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <nlohmann/json.hpp>

#include "furrow/daq/collector_sim.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"
#include "support/daemon.hpp"
#include "support/temp_dir.hpp"

namespace furrow::testing::daemon_helpers {

using nlohmann::json;
using namespace std::chrono_literals;

inline const std::string F = FURROW_EXE;

inline json api(const Daemon& d, const std::string& method, const std::string& target, const json& body = nullptr,
         int want_status = 0) {
  const auto r = web::http_request(d.endpoint(), method, target, body.is_null() ? "" : body.dump());
  if (want_status) {
    EXPECT_EQ(r.status, want_status) << method << " " << target << ": " << r.body;
  }
  return json::parse(r.body);
}

// Collector frames with the truth kept per frame, written at the collector's pace.
struct Collector {
  daq::CollectorSimOptions opts;
  std::unique_ptr<daq::CollectorSim> sim;
  explicit Collector(double depth, double duration_s, unsigned seed = 1) {
    opts.depth_setpoint_mm = depth;
    opts.duration_s = duration_s;
    opts.tare_s = 0.5;
    opts.entry_s = 0.5;
    opts.seed = seed;
    sim = std::make_unique<daq::CollectorSim>(opts, decoder::Calibration::builtin_default(),
                                              decoder::HitchGeometry::builtin_default());
  }
  // Sends frames [0, n) through `write`, paced at the sample rate, a few frames per write as a
  // serial bridge would deliver them. `skip(i)` frames are generated but not sent.
  template <class Write, class Skip>
  std::size_t send(std::size_t n, Write&& write, Skip&& skip, std::size_t per_write = 4) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<std::uint8_t> buf, one;
    std::size_t sent = 0;
    for (std::size_t i = 0; i < n; ++i) {
      one.clear();
      if (!sim->next(one)) break;
      if (!skip(i)) {
        buf.insert(buf.end(), one.begin(), one.end());
        ++sent;
      }
      if ((i + 1) % per_write == 0 || i + 1 == n) {
        if (!buf.empty()) write(buf);
        buf.clear();
        std::this_thread::sleep_until(start + std::chrono::microseconds(static_cast<long long>((i + 1) * 1e6 / opts.rate_hz)));
      }
    }
    return sent;
  }
  std::size_t frames() const { return sim->frame_count(); }
};

// Waits until the open run has committed `n` samples (or the time is up).
// Returns whether it did.
inline bool wait_committed(const Daemon& d, std::int64_t n, std::chrono::seconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto st = api(d, "GET", "/api/status");
    if (!st["open_run"].is_null() && st["open_run"]["committed"].get<std::int64_t>() >= n) return true;
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

// The stored samples' mean draft after the tare window against the simulator's true draft
// at the same sample times: the 1 % bound of the issue; ADC noise (+/-2 counts) is far below it.
inline void expect_draft_matches(const std::string& db, std::int64_t run_id, const Collector& c) {
  store::RunStore st(db);
  const auto samples = st.samples(run_id);
  ASSERT_FALSE(samples.empty());
  double got = 0, want = 0;
  std::size_t n = 0;
  const std::uint64_t seq0 = samples.front().seq;
  for (const auto& s : samples) {
    const double t = static_cast<double>(s.seq - seq0) / c.opts.rate_hz;
    if (t < c.opts.tare_s) continue;
    got += s.draft_n;
    want += c.sim->true_draft_n(t);
    ++n;
  }
  ASSERT_GT(n, 10u);
  EXPECT_NEAR(got / double(n), want / double(n), 0.01 * want / double(n));
}

// Same keys, recursively, as the documented example (values may differ). Keys in
// `free_keys` may be present or not (they depend on the source).
inline void expect_same_shape(const json& doc, const json& real, const std::string& where,
                       const std::set<std::string>& free_keys = {}) {
  if (!doc.is_object() || !real.is_object()) return;
  for (const auto& [k, v] : doc.items()) {
    if (free_keys.count(k)) continue;
    EXPECT_TRUE(real.contains(k)) << where << "." << k << " documented but missing";
    if (real.contains(k)) expect_same_shape(v, real[k], where + "." + k, free_keys);
  }
  for (const auto& [k, v] : real.items())
    if (!free_keys.count(k)) {
      EXPECT_TRUE(doc.contains(k)) << where << "." << k << " returned but not documented";
    }
}

// The collector side of a tcp-listen source; the daemon may still be binding its listener.
inline boost::asio::ip::tcp::socket connect_collector(boost::asio::io_context& io, unsigned short port) {
  boost::asio::ip::tcp::socket sock(io);
  for (int i = 0; i < 50; ++i) {
    boost::system::error_code ec;
    sock.connect({boost::asio::ip::make_address("127.0.0.1"), port}, ec);
    if (!ec) break;
    sock.close();
    std::this_thread::sleep_for(100ms);
  }
  return sock;
}

inline std::vector<std::string> base_args(const TempDir& dir, const std::string& source) {
  // The simulation worker is tested in tests/jobs; here it would only compete for the cores.
  // The soil calibration off: a finished run queues the printed preset's simulation at its
  // depth at once, which these tests check (the calibration's own tests are in tests/jobs).
  return {"--source", source, "--db", dir.file("f.db"), "--journal-dir", dir.file("journal"), "--port", "0", "--no-worker",
          "--soil-calibration", "off"};
}

// base_args on a UDP source at `udp`, with `config` written as the daemon's --config file.
inline std::vector<std::string> args_with_config(const TempDir& dir, unsigned short udp, const json& config) {
  const std::string path = dir.file("serve.json");
  std::ofstream(path) << config.dump();
  auto args = base_args(dir, "udp://127.0.0.1:" + std::to_string(udp));
  args.insert(args.end(), {"--config", path});
  return args;
}

// Sends a run of `seconds` (3 s) from the collector simulator over UDP, started with `fields`
// besides its depth and speed (a name, a repeat); returns the run id and its stored sample
// count once stopped, and the count of samples the collector delivered in `delivered`.
inline std::pair<std::int64_t, std::size_t> log_a_run(const Daemon& d, unsigned short udp, const TempDir& dir,
                                                      double seconds = 3.0, const json& fields = json::object(),
                                                      std::size_t* delivered = nullptr) {
  json start = fields;
  start["depth_setpoint_mm"] = 220;
  start["speed_setpoint_mps"] = 1.0;
  const std::int64_t id = api(d, "POST", "/api/runs", start, 201)["id"];
  Collector c(220, seconds, 5);
  boost::asio::io_context io;
  boost::asio::ip::udp::socket sock(io, boost::asio::ip::udp::v4());
  const boost::asio::ip::udp::endpoint to(boost::asio::ip::make_address("127.0.0.1"), udp);
  std::this_thread::sleep_for(300ms);
  c.send(c.frames(), [&](const std::vector<std::uint8_t>& b) { sock.send_to(boost::asio::buffer(b), to); },
         [](std::size_t) { return false; });
  const auto want = c.sim->truth()["samples_delivered"].get<std::int64_t>();
  wait_committed(d, want);
  api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  if (delivered) *delivered = static_cast<std::size_t>(want);
  store::RunStore st(dir.file("f.db"));
  return {id, st.samples(id).size()};
}

// Sets NAME=VALUE for the daemons started in its scope (they inherit the environment).
struct ScopedEnv {
  std::string name;
  ScopedEnv(std::string n, const std::string& value) : name(std::move(n)) { setenv(name.c_str(), value.c_str(), 1); }
  ~ScopedEnv() { unsetenv(name.c_str()); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;
};

}  // namespace furrow::testing::daemon_helpers
