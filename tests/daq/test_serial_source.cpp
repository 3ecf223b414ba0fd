// The serial source on real pseudo-terminals: collector frames written into the master arrive
// through serial://SLAVE in order; the master closing (a pulled USB adapter gives the same
// EIO) takes the link down naming the device, and it comes back up when the device appears
// again; a missing device is retried with backoff; a device in use is refused.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "daq/io_helpers.hpp"
#include "furrow/daq/collector_sim.hpp"
#include "furrow/daq/source.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::daq;
using namespace std::chrono_literals;
using furrow::testing::Collected;
using furrow::testing::fast_policy;
using furrow::testing::random_bytes;
using furrow::testing::run_until;
using furrow::testing::TempDir;

namespace {

// A pty pair in raw mode. The test writes into the master; the source opens the slave by path.
struct Pty {
  int master = -1, slave = -1;
  std::string path;
  Pty() {
    termios t{};
    cfmakeraw(&t);
    char name[256] = {};
    if (::openpty(&master, &slave, name, &t, nullptr) != 0) throw std::runtime_error("openpty failed");
    path = name;
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() { close(); }
  void close() {
    if (master >= 0) ::close(master);
    if (slave >= 0) ::close(slave);
    master = slave = -1;
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
};

// Writes everything into a non-blocking fd, waiting while it is full; false at the deadline.
bool write_all(int fd, const std::vector<std::uint8_t>& b, std::chrono::milliseconds timeout,
               const std::atomic<bool>* give_up = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < b.size()) {
    if (std::chrono::steady_clock::now() >= deadline || (give_up && *give_up)) return false;
    // Small writes, as a radio bridge delivers them.
    const ssize_t n = ::write(fd, b.data() + done, std::min<std::size_t>(b.size() - done, 509));
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, 20);
  }
  return true;
}

std::vector<std::uint8_t> collector_bytes(double seconds, std::uint64_t seed) {
  CollectorSimOptions o;
  o.duration_s = seconds;
  o.seed = seed;
  o.noise_bursts = 3;
  CollectorSim sim(o, decoder::Calibration::builtin_default(), decoder::HitchGeometry::builtin_default());
  std::vector<std::uint8_t> out;
  while (sim.next(out)) {
  }
  return out;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(SerialSource, CollectorFramesThroughAPtyArriveInOrder) {
  Pty pty;
  // Frames, then every byte value (XON/XOFF, CR, NUL... must pass untouched), then a lot more.
  auto bytes = collector_bytes(10, 1);  // 1000 frames
  for (int i = 0; i < 256; ++i) bytes.push_back(static_cast<std::uint8_t>(i));
  const auto more = random_bytes(200'000, 2);
  bytes.insert(bytes.end(), more.begin(), more.end());

  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "serial://" + pty.path + "?baud=115200", fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }, 5s)) << src->status().last_error;
  std::atomic<bool> give_up{false};
  bool wrote = false;
  std::thread writer([&] { wrote = write_all(pty.master, bytes, 20s, &give_up); });
  const bool all = run_until(io, [&] { return got.bytes.size() >= bytes.size(); }, 25s);
  give_up = true;
  writer.join();
  EXPECT_TRUE(wrote);
  ASSERT_TRUE(all) << got.bytes.size() << " of " << bytes.size();
  EXPECT_EQ(got.bytes, bytes);
  EXPECT_EQ(src->status().bytes, bytes.size());
  EXPECT_EQ(src->status().chunks, got.chunk_sizes.size());
  for (auto n : got.chunk_sizes) EXPECT_LE(n, 4096u);
  EXPECT_TRUE(std::is_sorted(got.arrivals.begin(), got.arrivals.end()));
  EXPECT_EQ(src->status().reconnects, 0u);
  EXPECT_EQ(src->status().attempts, 1u);
}

// The device disappears mid-stream and appears again under the same path (a symlink, as
// udev's /dev/serial/by-id/... links are): down naming the device, then up, reconnect counted.
TEST(SerialSource, DeviceGoneAndBackReconnects) {
  TempDir dir;
  const auto link = dir.path() / "ttyV0";
  auto pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->path, link);

  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "serial://" + link.string(), fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }, 5s)) << src->status().last_error;
  const auto a = collector_bytes(2, 3);
  ASSERT_TRUE(write_all(pty->master, a, 5s));
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size(); }));

  // Unplugged: the master closes, the slave reads EIO; the link goes away.
  pty.reset();
  std::filesystem::remove(link);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::down; }));
  EXPECT_TRUE(contains(src->status().last_error, link.string())) << src->status().last_error;
  const auto attempts = src->status().attempts;
  // While it is away, reopening fails and is retried.
  ASSERT_TRUE(run_until(io, [&] { return src->status().attempts >= attempts + 2; }));
  EXPECT_TRUE(contains(src->status().last_error, link.string() + ": No such file or directory"))
      << src->status().last_error;
  EXPECT_EQ(src->status().state, LinkState::down);

  // Plugged in again.
  pty = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty->path, link);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }, 5s)) << src->status().last_error;
  EXPECT_EQ(src->status().reconnects, 1u);
  const auto b = collector_bytes(2, 4);
  ASSERT_TRUE(write_all(pty->master, b, 5s));
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size() + b.size(); }));
  auto want = a;
  want.insert(want.end(), b.begin(), b.end());
  EXPECT_EQ(got.bytes, want);
  // The status calls saw up, down, up.
  std::vector<LinkState> seen;
  for (const auto& s : got.statuses)
    if (seen.empty() || seen.back() != s.state) seen.push_back(s.state);
  EXPECT_EQ(seen, (std::vector<LinkState>{LinkState::up, LinkState::down, LinkState::up}));
}

TEST(SerialSource, MissingDeviceIsDownAndRetried) {
  const std::string dev = "/dev/ttyFURROW-no-such-device";
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "serial://" + dev + "?baud=9600", fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return got.statuses.size() >= 4; }));
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_EQ(src->status().last_error, dev + ": No such file or directory");
  EXPECT_GE(src->status().attempts, 4u);
  for (const auto& s : got.statuses) EXPECT_EQ(s.state, LinkState::down);
  // Backoff: attempts keep coming but are spaced (20, 40, 80, 100, 100 ms ...).
  const auto before = src->status().attempts;
  furrow::testing::run_for(io, 300ms);
  EXPECT_GE(src->status().attempts, before + 1);
  EXPECT_LE(src->status().attempts, before + 8);
  src->stop();
  const auto n = got.statuses.size();
  furrow::testing::run_for(io, 200ms);
  EXPECT_EQ(got.statuses.size(), n);  // no handler after stop
}

TEST(SerialSource, DeviceInUseIsRefused) {
  Pty pty;
  boost::asio::io_context io;
  Collected first, second;
  auto a = make_source(io, "serial://" + pty.path, fast_policy());
  first.start(*a);
  ASSERT_TRUE(run_until(io, [&] { return a->status().state == LinkState::up; }));
  auto b = make_source(io, "serial://" + pty.path, fast_policy());
  second.start(*b);
  ASSERT_TRUE(run_until(io, [&] { return b->status().state == LinkState::down; }));
  EXPECT_TRUE(contains(b->status().last_error, pty.path + ": device is busy")) << b->status().last_error;
  // When the first lets go, the second gets it.
  a.reset();
  ASSERT_TRUE(run_until(io, [&] { return b->status().state == LinkState::up; }));
}

TEST(SerialSource, NotATerminalIsAnErrorNamingIt) {
  TempDir dir;
  const auto file = dir.path() / "plain-file";
  std::ofstream(file) << "x";
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "serial://" + file.string(), fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::down; }));
  EXPECT_TRUE(contains(src->status().last_error, file.string() + ": not a serial device")) << src->status().last_error;
}

namespace {

// socat making a virtual null-modem cable with stable paths (as an operator would to test
// without the radio): bytes written into one end come out of the other.
struct Socat {
  pid_t pid = -1;
  Socat(const std::string& a, const std::string& b) {
    pid = ::fork();
    if (pid == 0) {
      const std::string pa = "pty,raw,echo=0,link=" + a, pb = "pty,raw,echo=0,link=" + b;
      ::execlp("socat", "socat", pa.c_str(), pb.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Socat() { kill(); }
  void kill() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    int st = 0;
    ::waitpid(pid, &st, 0);
    pid = -1;
  }
};

bool wait_for_paths(const std::vector<std::filesystem::path>& ps, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::all_of(ps.begin(), ps.end(), [](const auto& p) { return std::filesystem::exists(p); })) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

int open_raw(const std::filesystem::path& p) {
  const int fd = ::open(p.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd >= 0) {
    termios t{};
    ::tcgetattr(fd, &t);
    cfmakeraw(&t);
    ::tcsetattr(fd, TCSANOW, &t);
  }
  return fd;
}

}  // namespace

TEST(SerialSource, ThroughSocatAndSocatRestarted) {
  if (std::system("command -v socat >/dev/null 2>&1") != 0) GTEST_SKIP() << "socat not installed";
  TempDir dir;
  const auto v0 = dir.path() / "ttyV0", v1 = dir.path() / "ttyV1";
  auto socat = std::make_unique<Socat>(v0.string(), v1.string());
  ASSERT_TRUE(wait_for_paths({v0, v1}, 5s));
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "serial://" + v1.string() + "?baud=115200", fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }, 5s)) << src->status().last_error;
  int w = open_raw(v0);
  ASSERT_GE(w, 0);
  const auto a = collector_bytes(3, 5);
  ASSERT_TRUE(write_all(w, a, 5s));
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size(); }));
  ::close(w);

  socat->kill();  // the cable is pulled
  std::error_code ec;
  std::filesystem::remove(v0, ec);  // in case socat left its links behind
  std::filesystem::remove(v1, ec);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::down; }));
  EXPECT_TRUE(contains(src->status().last_error, v1.string())) << src->status().last_error;

  socat = std::make_unique<Socat>(v0.string(), v1.string());
  ASSERT_TRUE(wait_for_paths({v0, v1}, 5s));
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }, 5s)) << src->status().last_error;
  EXPECT_EQ(src->status().reconnects, 1u);
  w = open_raw(v0);
  ASSERT_GE(w, 0);
  const auto b = collector_bytes(3, 6);
  ASSERT_TRUE(write_all(w, b, 5s));
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size() + b.size(); }));
  ::close(w);
  auto want = a;
  want.insert(want.end(), b.begin(), b.end());
  EXPECT_EQ(got.bytes, want);
}
