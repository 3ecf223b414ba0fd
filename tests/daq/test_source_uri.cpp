// Source URIs: parsing, the scheme table, parameter errors that name the parameter, status JSON.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>

#include "furrow/common/error.hpp"
#include "furrow/daq/source.hpp"

using namespace furrow;
using namespace furrow::daq;

namespace {

// The message of the Error that make_source throws for `uri` ("" if none).
std::string make_error(const std::string& uri) {
  boost::asio::io_context io;
  try {
    auto s = make_source(io, uri);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SourceUri, Parses) {
  auto u = SourceUri::parse("serial:///dev/ttyUSB0?baud=115200");
  EXPECT_EQ(u.scheme, "serial");
  EXPECT_EQ(u.target, "/dev/ttyUSB0");
  EXPECT_EQ(u.query.at("baud"), "115200");
  EXPECT_EQ(u.text, "serial:///dev/ttyUSB0?baud=115200");

  u = SourceUri::parse("serial:/dev/pts/3");
  EXPECT_EQ(u.scheme, "serial");
  EXPECT_EQ(u.target, "/dev/pts/3");
  EXPECT_TRUE(u.query.empty());

  u = SourceUri::parse("tcp://bridge.local:8899");
  EXPECT_EQ(u.scheme, "tcp");
  EXPECT_EQ(u.target, "bridge.local:8899");

  u = SourceUri::parse("tcp-listen://127.0.0.1:5000");
  EXPECT_EQ(u.scheme, "tcp-listen");
  EXPECT_EQ(u.target, "127.0.0.1:5000");

  u = SourceUri::parse("file:///data/run%2012.journal?rate=max&clock=original");
  EXPECT_EQ(u.target, "/data/run 12.journal");
  EXPECT_EQ(u.query.size(), 2u);
  EXPECT_EQ(u.query.at("clock"), "original");

  u = SourceUri::parse("file://recordings/a.bin");
  EXPECT_EQ(u.target, "recordings/a.bin");
}

TEST(SourceUri, BadUrisAreErrorsNamingThem) {
  for (const std::string bad : {"", "/dev/ttyUSB0", "serial://", "Serial:///dev/x", "tcp://h:1?x", "tcp://h:1?a=1&a=2",
                                "file:///x%2"}) {
    try {
      SourceUri::parse(bad);
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(MakeSource, ErrorsNameTheSchemeOrParameter) {
  auto has = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  std::string m = make_error("modem:///dev/ttyACM0");
  EXPECT_TRUE(has(m, "unknown scheme 'modem'")) << m;
  EXPECT_TRUE(has(m, "serial")) << m;  // lists the known ones

  m = make_error("serial:///dev/ttyUSB0?baud=300");
  EXPECT_TRUE(has(m, "parameter 'baud'") && has(m, "300")) << m;
  m = make_error("serial:///dev/ttyUSB0?baud=230400");
  EXPECT_TRUE(has(m, "parameter 'baud'")) << m;
  m = make_error("serial:///dev/ttyUSB0?baud=fast");
  EXPECT_TRUE(has(m, "parameter 'baud'")) << m;
  m = make_error("serial:///dev/ttyUSB0?parity=even");
  EXPECT_TRUE(has(m, "unknown parameter 'parity'")) << m;
  m = make_error("serial://ttyUSB0");
  EXPECT_TRUE(has(m, "absolute path")) << m;
  for (const char* ok : {"serial:///dev/ttyUSB0", "serial:///dev/ttyUSB0?baud=9600", "serial:/dev/pts/3?baud=57600",
                         "serial:///dev/ttyUSB0?baud=115200"})
    EXPECT_EQ(make_error(ok), "") << ok;

  m = make_error("tcp://bridge.local");
  EXPECT_TRUE(has(m, "expected host:port")) << m;
  m = make_error("tcp://bridge.local:70000");
  EXPECT_TRUE(has(m, "bad port '70000'")) << m;
  m = make_error("tcp://:5000");
  EXPECT_TRUE(has(m, "no host")) << m;
  m = make_error("tcp://::1:5000");
  EXPECT_TRUE(has(m, "brackets")) << m;
  EXPECT_EQ(make_error("tcp://[::1]:5000"), "");
  EXPECT_EQ(make_error("tcp-listen://5000"), "");
  EXPECT_EQ(make_error("udp://:5000"), "");
  m = make_error("udp://127.0.0.1:abc");
  EXPECT_TRUE(has(m, "bad port 'abc'")) << m;

  m = make_error("file:///tmp/x?rate=fast");
  EXPECT_TRUE(has(m, "parameter 'rate'") && has(m, "fast")) << m;
  m = make_error("file:///tmp/x?bytes_per_s=0");
  EXPECT_TRUE(has(m, "parameter 'bytes_per_s'")) << m;
  m = make_error("file:///tmp/x?clock=gps");
  EXPECT_TRUE(has(m, "parameter 'clock'")) << m;
  EXPECT_EQ(make_error("file:///tmp/x?rate=max&max_gap_ms=500&clock=original"), "");

  boost::asio::io_context io;
  ReconnectPolicy bad;
  bad.factor = 0.5;
  try {
    auto s = make_source(io, "tcp://127.0.0.1:1", bad);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_TRUE(has(e.what(), "reconnect policy")) << e.what();
  }
}

TEST(SourceStatus, JsonAndStateNames) {
  EXPECT_STREQ(link_state_name(LinkState::connecting), "connecting");
  EXPECT_STREQ(link_state_name(LinkState::up), "up");
  EXPECT_STREQ(link_state_name(LinkState::down), "down");
  EXPECT_STREQ(link_state_name(LinkState::finished), "finished");
  SourceStatus s;
  s.uri = "serial:///dev/ttyUSB0";
  s.state = LinkState::down;
  s.last_error = "/dev/ttyUSB0: No such file or directory";
  s.bytes = 23;
  s.chunks = 1;
  s.reconnects = 2;
  s.attempts = 5;
  s.state_since = Clock::time_point(std::chrono::microseconds(1'797'120'000'123'456));
  const auto j = s.to_json();
  EXPECT_EQ(j.at("uri"), "serial:///dev/ttyUSB0");
  EXPECT_EQ(j.at("state"), "down");
  EXPECT_EQ(j.at("last_error"), "/dev/ttyUSB0: No such file or directory");
  EXPECT_EQ(j.at("bytes"), 23);
  EXPECT_EQ(j.at("chunks"), 1);
  EXPECT_EQ(j.at("reconnects"), 2);
  EXPECT_EQ(j.at("attempts"), 5);
  EXPECT_EQ(j.at("state_since"), "2026-12-13T00:00:00.123Z");
  EXPECT_EQ(j.at("state_since_unix_us"), 1'797'120'000'123'456);
  EXPECT_EQ(j.at("local"), "");
  EXPECT_EQ(j.at("peer"), "");
}

TEST(MakeSource, StatusBeforeStartAndNoHandlersWithoutRun) {
  boost::asio::io_context io;
  auto s = make_source(io, "udp://127.0.0.1:0");
  EXPECT_EQ(s->status().state, LinkState::connecting);
  EXPECT_EQ(s->status().uri, "udp://127.0.0.1:0");
  int calls = 0;
  s->start([&](auto, auto) { ++calls; }, [&](const SourceStatus&) { ++calls; });
  EXPECT_EQ(calls, 0);  // never from inside start()
  s->stop();
  io.run_for(std::chrono::milliseconds(50));
  EXPECT_EQ(calls, 0);  // stopped before the io thread ran anything
}
