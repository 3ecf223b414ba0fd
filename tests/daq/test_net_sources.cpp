// TCP client, TCP listen and UDP sources on 127.0.0.1 (ports from binding port 0): every
// byte arrives, in order; peers going away and coming back are reconnects; no handler runs
// after stop().
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <atomic>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/write.hpp>

#include "daq/io_helpers.hpp"
#include "furrow/daq/journal.hpp"
#include "furrow/daq/source.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::daq;
using namespace std::chrono_literals;
using boost::asio::ip::tcp;
using boost::asio::ip::udp;
using furrow::testing::Collected;
using furrow::testing::fast_policy;
using furrow::testing::random_bytes;
using furrow::testing::run_until;

namespace {

const auto kLoopback = boost::asio::ip::make_address("127.0.0.1");

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

unsigned short port_of(const std::string& hostport) {
  return static_cast<unsigned short>(std::stoul(hostport.substr(hostport.rfind(':') + 1)));
}

void listen_on(tcp::acceptor& acc, unsigned short port) {
  acc.open(tcp::v4());
  acc.set_option(tcp::acceptor::reuse_address(true));
  acc.bind({kLoopback, port});
  acc.listen();
}

std::vector<std::uint8_t> cat(std::vector<std::uint8_t> a, const std::vector<std::uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

TEST(TcpSource, ReadsAndReconnectsWhenThePeerGoesAway) {
  boost::asio::io_context io;
  tcp::acceptor acc(io);
  listen_on(acc, 0);
  const auto port = acc.local_endpoint().port();
  const std::string addr = "127.0.0.1:" + std::to_string(port);

  Collected got;
  auto src = make_source(io, "tcp://" + addr, fast_policy());
  tcp::socket server(io);
  bool accepted = false;
  acc.async_accept(server, [&](const boost::system::error_code& ec) { accepted = !ec; });
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return accepted && src->status().state == LinkState::up; }));
  EXPECT_EQ(src->status().peer, addr);
  EXPECT_TRUE(contains(src->status().local, "127.0.0.1:"));

  const auto a = random_bytes(300'000, 1);
  boost::asio::async_write(server, boost::asio::buffer(a), [](auto, auto) {});
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size(); }));

  // The bridge goes away: the peer closes and nobody listens any more.
  server.close();
  acc.close();
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::down; }));
  EXPECT_TRUE(contains(src->status().last_error, addr)) << src->status().last_error;
  const auto attempts = src->status().attempts;
  ASSERT_TRUE(run_until(io, [&] { return src->status().attempts >= attempts + 2; }));
  EXPECT_TRUE(contains(src->status().last_error, addr + ": Connection refused")) << src->status().last_error;

  // Back again on the same port.
  tcp::acceptor acc2(io);
  listen_on(acc2, port);
  tcp::socket server2(io);
  accepted = false;
  acc2.async_accept(server2, [&](const boost::system::error_code& ec) { accepted = !ec; });
  ASSERT_TRUE(run_until(io, [&] { return accepted && src->status().state == LinkState::up; }));
  EXPECT_EQ(src->status().reconnects, 1u);
  const auto b = random_bytes(100'000, 2);
  boost::asio::async_write(server2, boost::asio::buffer(b), [](auto, auto) {});
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size() + b.size(); }));
  EXPECT_EQ(got.bytes, cat(a, b));
  EXPECT_EQ(src->status().bytes, a.size() + b.size());

  src->stop();
  const auto chunks = got.chunk_sizes.size(), statuses = got.statuses.size();
  boost::asio::async_write(server2, boost::asio::buffer(b), [](auto, auto) {});
  server2.shutdown(tcp::socket::shutdown_send);
  furrow::testing::run_for(io, 200ms);
  EXPECT_EQ(got.chunk_sizes.size(), chunks);  // no handler after stop
  EXPECT_EQ(got.statuses.size(), statuses);
}

TEST(TcpSource, RefusedFromTheStartIsDownAndRetried) {
  boost::asio::io_context io;
  unsigned short port = 0;
  {
    tcp::acceptor acc(io);
    listen_on(acc, 0);
    port = acc.local_endpoint().port();
  }  // closed: nobody listens there now
  Collected got;
  auto src = make_source(io, "tcp://127.0.0.1:" + std::to_string(port), fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return got.statuses.size() >= 3; }));
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_TRUE(contains(src->status().last_error, "127.0.0.1:" + std::to_string(port) + ": Connection refused"))
      << src->status().last_error;
  EXPECT_GE(src->status().attempts, 3u);
}

TEST(TcpListenSource, OneBridgeAtATimeAndKeepsListening) {
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "tcp-listen://0", fast_policy());  // only a port: 127.0.0.1
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return !src->status().local.empty(); }));
  EXPECT_EQ(src->status().state, LinkState::connecting);
  ASSERT_TRUE(contains(src->status().local, "127.0.0.1:")) << src->status().local;
  const tcp::endpoint ep(kLoopback, port_of(src->status().local));

  tcp::socket c1(io);
  c1.connect(ep);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }));
  EXPECT_EQ(src->status().peer, "127.0.0.1:" + std::to_string(c1.local_endpoint().port()));

  // A second bridge connects while the first is up: it waits (its bytes too) until the first
  // drops; nothing is lost and the first's bytes come first.
  tcp::socket c2(io);
  c2.connect(ep);
  const auto b = random_bytes(20'000, 4);
  boost::asio::async_write(c2, boost::asio::buffer(b), [](auto, auto) {});
  const auto a = random_bytes(250'000, 3);
  boost::asio::async_write(c1, boost::asio::buffer(a), [&](const boost::system::error_code&, std::size_t) {
    c1.close();
  });
  ASSERT_TRUE(run_until(io, [&] { return got.bytes.size() >= a.size() + b.size(); }));
  EXPECT_EQ(got.bytes, cat(a, b));
  EXPECT_EQ(src->status().state, LinkState::up);
  EXPECT_EQ(src->status().reconnects, 1u);

  // The second goes too: waiting again, the error names the address and the peer.
  const auto c2_port = c2.local_endpoint().port();
  c2.close();
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::connecting; }));
  EXPECT_TRUE(contains(src->status().last_error, src->status().local + ": peer 127.0.0.1:" + std::to_string(c2_port)))
      << src->status().last_error;
  EXPECT_TRUE(src->status().peer.empty());

  // And a third connects, sends, disconnects.
  tcp::socket c3(io);
  c3.connect(ep);
  const auto c = random_bytes(5000, 5);
  boost::asio::async_write(c3, boost::asio::buffer(c), [&](auto, auto) { c3.close(); });
  ASSERT_TRUE(run_until(io, [&] {
    return got.bytes.size() >= a.size() + b.size() + c.size() && src->status().state == LinkState::connecting;
  }));
  EXPECT_EQ(got.bytes, cat(cat(a, b), c));
  EXPECT_EQ(src->status().reconnects, 2u);
  std::vector<LinkState> seen;
  for (const auto& s : got.statuses)
    if (seen.empty() || seen.back() != s.state) seen.push_back(s.state);
  using L = LinkState;  // c1 up, c1 gone, c2 up, c2 gone, c3 up, c3 gone
  EXPECT_EQ(seen, (std::vector<L>{L::connecting, L::up, L::connecting, L::up, L::connecting, L::up, L::connecting}));
}

TEST(TcpListenSource, PortInUseIsDownAndRetried) {
  boost::asio::io_context io;
  tcp::acceptor taken(io);
  taken.open(tcp::v4());
  taken.bind({kLoopback, 0});
  taken.listen();
  const auto port = taken.local_endpoint().port();
  Collected got;
  auto src = make_source(io, "tcp-listen://127.0.0.1:" + std::to_string(port), fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().attempts >= 3; }));
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_TRUE(contains(src->status().last_error, "127.0.0.1:" + std::to_string(port) + ": cannot listen: Address already in use"))
      << src->status().last_error;
  taken.close();
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::connecting; }));
  EXPECT_EQ(src->status().local, "127.0.0.1:" + std::to_string(port));
}

TEST(UdpSource, EachDatagramIsAChunkInOrder) {
  boost::asio::io_context io;
  Collected got;
  auto src = make_source(io, "udp://0", fast_policy());  // only a port: 127.0.0.1
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }));
  ASSERT_TRUE(contains(src->status().local, "127.0.0.1:")) << src->status().local;
  const udp::endpoint ep(kLoopback, port_of(src->status().local));

  udp::socket tx(io, udp::endpoint(kLoopback, 0));
  std::mt19937_64 rng(7);
  std::vector<std::uint8_t> all;
  std::vector<std::size_t> sizes;
  for (int batch = 0; batch < 20; ++batch) {
    for (int i = 0; i < 25; ++i) {
      std::size_t n = 1 + rng() % 1400;
      if (batch == 5 && i == 0) n = 9000;    // larger than a serial read...
      if (batch == 9 && i == 3) n = 65000;   // ... and near the largest datagram: still whole
      const auto d = random_bytes(n, rng());
      tx.send_to(boost::asio::buffer(d), ep);
      all.insert(all.end(), d.begin(), d.end());
      sizes.push_back(n);
    }
    // Lock step, so the socket buffer never overflows (UDP itself does not retransmit).
    ASSERT_TRUE(run_until(io, [&] { return got.chunk_sizes.size() >= sizes.size(); })) << batch;
  }
  EXPECT_EQ(got.chunk_sizes, sizes);
  EXPECT_EQ(got.bytes, all);
  EXPECT_EQ(src->status().chunks, sizes.size());
  EXPECT_EQ(src->status().bytes, all.size());
}

TEST(UdpSource, PortInUseIsDownNamingTheAddress) {
  boost::asio::io_context io;
  udp::socket taken(io, udp::endpoint(kLoopback, 0));
  const auto port = taken.local_endpoint().port();
  Collected got;
  auto src = make_source(io, "udp://127.0.0.1:" + std::to_string(port), fast_policy());
  got.start(*src);
  ASSERT_TRUE(run_until(io, [&] { return src->status().attempts >= 2; }));
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_TRUE(contains(src->status().last_error, "127.0.0.1:" + std::to_string(port) + ": cannot bind"))
      << src->status().last_error;
  taken.close();
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }));
}

// Sources destroyed at any moment (right after start, while connecting, while data flows):
// no handler runs afterwards, and nothing is touched after the source is gone.
TEST(Sources, DestroyedAtAnyMoment) {
  boost::asio::io_context io;
  tcp::acceptor acc(io);
  listen_on(acc, 0);
  const auto port = acc.local_endpoint().port();
  std::vector<std::shared_ptr<tcp::socket>> servers;
  std::function<void()> accept_loop = [&] {
    auto s = std::make_shared<tcp::socket>(io);
    acc.async_accept(*s, [&, s](const boost::system::error_code& ec) {
      if (ec) return;
      servers.push_back(s);
      auto data = std::make_shared<std::vector<std::uint8_t>>(random_bytes(1 << 20, 1));
      boost::asio::async_write(*s, boost::asio::buffer(*data), [data](auto, auto) {});
      accept_loop();
    });
  };
  accept_loop();
  int after = 0;
  for (int i = 0; i < 30; ++i) {
    bool dead = false;
    auto src = make_source(io, i % 3 == 2 ? "udp://0" : "tcp://127.0.0.1:" + std::to_string(port), fast_policy());
    src->start([&](auto, auto) { after += dead; }, [&](const SourceStatus&) { after += dead; });
    furrow::testing::run_for(io, std::chrono::milliseconds(i % 5));
    src->stop();
    dead = true;
    src.reset();
    furrow::testing::run_for(io, 1ms);
  }
  furrow::testing::run_for(io, 100ms);
  EXPECT_EQ(after, 0);
  acc.close();
  for (auto& s : servers) s->close();
}

// stop() from another thread while the io thread is delivering: it waits for a running
// handler, and none starts after it returned.
TEST(Sources, StopFromAnotherThread) {
  boost::asio::io_context io;
  std::atomic<bool> stopped{false};
  std::atomic<int> after{0};
  std::atomic<std::uint64_t> bytes{0};
  auto src = make_source(io, "tcp-listen://0", fast_policy());
  src->start(
      [&](std::span<const std::uint8_t> b, Clock::time_point) {
        if (stopped) ++after;
        bytes += b.size();
      },
      [&](const SourceStatus&) {
        if (stopped) ++after;
      });
  ASSERT_TRUE(run_until(io, [&] { return !src->status().local.empty(); }));
  const tcp::endpoint ep(kLoopback, port_of(src->status().local));

  auto guard = boost::asio::make_work_guard(io);
  std::thread io_thread([&] { io.run(); });
  std::atomic<bool> quit{false};
  std::thread client([&] {
    boost::asio::io_context cio;
    tcp::socket s(cio);
    boost::system::error_code ec;
    s.connect(ep, ec);
    const auto chunk = random_bytes(1000, 8);
    while (!ec && !quit) boost::asio::write(s, boost::asio::buffer(chunk), ec);
  });
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (bytes < 200'000 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  EXPECT_GE(bytes, 200'000u);
  src->stop();
  stopped = true;
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(after, 0);
  quit = true;
  guard.reset();
  io.stop();
  io_thread.join();
  client.join();  // its connection was closed by the stop, or it saw `quit`
}

// A connect that hangs (the peer's accept queue is full, so its SYNs are dropped) is given up
// after policy.connect_timeout and retried.
TEST(TcpSource, ConnectTimeout) {
  boost::asio::io_context io;
  tcp::acceptor acc(io);
  acc.open(tcp::v4());
  acc.bind({kLoopback, 0});
  acc.listen(0);  // never accepted: the queue fills at once
  const tcp::endpoint ep = acc.local_endpoint();
  std::vector<std::unique_ptr<tcp::socket>> fillers;
  for (int i = 0; i < 4; ++i) {
    auto s = std::make_unique<tcp::socket>(io);
    s->open(tcp::v4());
    s->non_blocking(true);
    // A plain non-blocking connect (Asio's synchronous connect would wait for it): in
    // progress or done, either way it takes a queue slot.
    ::connect(s->native_handle(), ep.data(), static_cast<socklen_t>(ep.size()));
    fillers.push_back(std::move(s));
  }
  auto policy = fast_policy();
  policy.connect_timeout = 300ms;
  Collected got;
  auto src = make_source(io, "tcp://127.0.0.1:" + std::to_string(ep.port()), policy);
  got.start(*src);
  const bool timed_out = run_until(io, [&] { return contains(src->status().last_error, "timed out"); }, 10s);
  if (!timed_out && src->status().state == LinkState::up)
    GTEST_SKIP() << "this kernel completed the connect despite the full queue";
  ASSERT_TRUE(timed_out) << src->status().last_error;
  EXPECT_EQ(src->status().state, LinkState::down);
  EXPECT_TRUE(contains(src->status().last_error, "127.0.0.1:" + std::to_string(ep.port()) + ": connect timed out"))
      << src->status().last_error;
}

// What the daemon does: journal every chunk as it arrives, then replay the journal as a
// source. The replay delivers the same bytes in the same chunks.
TEST(Sources, JournalOfALiveSourceReplaysTheSameChunks) {
  furrow::testing::TempDir dir;
  const auto path = dir.path() / "live.journal";
  boost::asio::io_context io;
  Collected live;
  auto journal = std::make_unique<JournalWriter>(path);
  auto src = make_source(io, "udp://0", fast_policy());
  src->start(
      [&](std::span<const std::uint8_t> b, Clock::time_point t) {
        journal->append(std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count(), b);
        live.chunk_handler()(b, t);
      },
      live.status_handler());
  ASSERT_TRUE(run_until(io, [&] { return src->status().state == LinkState::up; }));
  const udp::endpoint ep(kLoopback, port_of(src->status().local));
  udp::socket tx(io, udp::endpoint(kLoopback, 0));
  for (int i = 0; i < 40; ++i) {
    const auto d = random_bytes(10 + static_cast<std::size_t>(i) * 13, static_cast<std::uint64_t>(i));
    tx.send_to(boost::asio::buffer(d), ep);
    ASSERT_TRUE(run_until(io, [&] { return live.chunk_sizes.size() > static_cast<std::size_t>(i); }));
    furrow::testing::run_for(io, 2ms);
  }
  src.reset();
  journal->flush();
  journal.reset();

  Collected replay;
  auto file = make_source(io, "file://" + path.string() + "?rate=realtime&clock=original");
  replay.start(*file);
  ASSERT_TRUE(run_until(io, [&] { return file->status().state == LinkState::finished; }));
  EXPECT_EQ(replay.bytes, live.bytes);
  EXPECT_EQ(replay.chunk_sizes, live.chunk_sizes);
  ASSERT_EQ(replay.arrivals.size(), live.arrivals.size());
  for (std::size_t i = 0; i < live.arrivals.size(); ++i)
    EXPECT_EQ(std::chrono::duration_cast<std::chrono::microseconds>(replay.arrivals[i] - live.arrivals[i]).count(), 0);
}
