// The HTTP layer on a real loopback socket: routing, errors, limits, token, SSE.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

#include "furrow/web/http_client.hpp"
#include "furrow/web/http_server.hpp"

using namespace furrow::web;
using namespace std::chrono_literals;

namespace {
struct Server {
  boost::asio::io_context io;
  Router router;
  std::unique_ptr<HttpServer> server;
  std::thread thread;
  std::shared_ptr<EventStream> stream;
  std::atomic<bool> closed{false};
  Server(std::optional<std::string> token = std::nullopt) {
    router.add(http::verb::get, "/api/hello", [](const Request&) { return Response::json({{"hello", "field"}}); });
    router.add(http::verb::post, "/api/echo/{name}", [](const Request& r) {
      return Response::json({{"name", r.params.at("name")}, {"body", r.json_body()}}, 201);
    });
    router.add_stream("/api/live", [this](const Request&, std::shared_ptr<EventStream> s) {
      s->on_close([this] { closed = true; });
      stream = s;
    });
    ServerLimits limits;
    limits.max_body_bytes = 1024;
    limits.request_timeout = 1s;
    server = std::make_unique<HttpServer>(io, "127.0.0.1", 0, router, token, limits);
    thread = std::thread([this] { io.run(); });
  }
  ~Server() {
    boost::asio::post(io, [this] { server->stop(); io.stop(); });
    thread.join();
  }
  Endpoint ep() const {
    Endpoint e;
    e.port = server->port();
    return e;
  }
};
}  // namespace

TEST(Http, RoutesAndErrors) {
  Server s;
  auto r = http_request(s.ep(), "GET", "/api/hello");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "application/json");
  EXPECT_EQ(nlohmann::json::parse(r.body)["hello"], "field");
  r = http_request(s.ep(), "POST", "/api/echo/plough", R"({"x": 1})");
  EXPECT_EQ(r.status, 201);
  EXPECT_EQ(nlohmann::json::parse(r.body)["name"], "plough");
  r = http_request(s.ep(), "POST", "/api/echo/plough", "{not json");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(nlohmann::json::parse(r.body)["error"].get<std::string>().find("invalid JSON"), std::string::npos);
  EXPECT_EQ(http_request(s.ep(), "GET", "/api/nope").status, 404);
  EXPECT_EQ(http_request(s.ep(), "DELETE", "/api/hello").status, 405);
  EXPECT_EQ(http_request(s.ep(), "GET", "/api/../etc/passwd").status, 400);
  EXPECT_EQ(http_request(s.ep(), "GET", "/api/%2e%2e/%2e%2e/etc/passwd").status, 400);
  EXPECT_EQ(http_request(s.ep(), "POST", "/api/echo/x", std::string(5000, 'a')).status, 413);
}

TEST(Http, TokenCheckedOnEveryRequest) {
  Server s(std::string("0123456789abcdef"));
  auto ep = s.ep();
  EXPECT_EQ(http_request(ep, "GET", "/api/hello").status, 401);
  EXPECT_EQ(http_request(ep, "GET", "/api/hello?token=0123456789abcdef").status, 200);
  ep.token = "0123456789abcdef";
  EXPECT_EQ(http_request(ep, "GET", "/api/hello").status, 200);
  ep.token = "wrong-wrong-wrong";
  EXPECT_EQ(http_request(ep, "GET", "/api/hello").status, 401);
}

TEST(Http, SlowRequestIsCutOff) {
  Server s;
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket sock(io);
  sock.connect({boost::asio::ip::make_address("127.0.0.1"), s.server->port()});
  boost::asio::write(sock, boost::asio::buffer(std::string("GET /api/hello HTTP/1.1\r\nHost: x\r\n")));  // never finished
  const auto t0 = std::chrono::steady_clock::now();
  char buf[16];
  boost::system::error_code ec;
  sock.read_some(boost::asio::buffer(buf), ec);  // returns when the server closes
  EXPECT_TRUE(ec) << "the server closed the connection";
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  EXPECT_EQ(http_request(s.ep(), "GET", "/api/hello").status, 200) << "and keeps serving";
}

TEST(Http, ServerSentEvents) {
  Server s;
  std::vector<std::string> got;
  std::thread reader([&] {
    read_event_stream(s.ep(), "/api/live", [&](const std::string& ev, const std::string& data) {
      got.push_back(ev + ":" + data);
      return got.size() < 3;
    }, 5s);
  });
  for (int i = 0; i < 100 && !s.stream; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(s.stream);
  for (int i = 0; i < 3; ++i)
    boost::asio::post(s.io, [&s, i] { s.stream->send("{\"n\":" + std::to_string(i) + "}", "sample"); });
  reader.join();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[2], "sample:{\"n\":2}");
  // The client went away: the stream notices and closes (and sending to it is harmless).
  for (int i = 0; i < 200 && !s.closed; ++i) {
    boost::asio::post(s.io, [&] { s.stream->send("x"); });
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(s.closed);
  boost::asio::post(s.io, [&] { EXPECT_FALSE(s.stream->open()); });
}
