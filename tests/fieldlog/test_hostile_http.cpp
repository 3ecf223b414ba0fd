// What a request can do to the HTTP layer, on a real loopback socket: bytes that are not UTF-8,
// numbers out of range, nesting, handlers that throw. Each answer is checked, and after each
// the server must still answer a plain request.
#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

#include <boost/asio/post.hpp>

#include "furrow/common/text.hpp"
#include "furrow/web/http_client.hpp"
#include "furrow/web/http_server.hpp"

using namespace furrow::web;

namespace {

void add_routes(Router& router) {
  router.add(http::verb::get, "/api/hello", [](const Request&) { return Response::json({{"hello", "field"}}); });
  router.add(http::verb::get, "/api/echo/{name}", [](const Request& r) {
    return Response::json({{"name", r.params.at("name")}, {"query", r.query}});
  });
  router.add(http::verb::post, "/api/body", [](const Request& r) { return Response::json(r.json_body()); });
  // Handlers that fail the ways handlers do: a plain exception, a JSON type error, an
  // invalid byte in what they answer.
  router.add(http::verb::get, "/api/throws", [](const Request&) -> Response { throw std::runtime_error("boom"); });
  router.add(http::verb::get, "/api/type-error", [](const Request&) {
    const nlohmann::json j = "text";
    return Response::json({{"n", j.get<int>()}});
  });
  router.add(http::verb::get, "/api/bad-bytes", [](const Request&) {
    return Response::json({{"name", std::string("plough \xff share")}});
  });
}

struct Server {
  boost::asio::io_context io;
  Router router;
  std::unique_ptr<HttpServer> server;
  std::thread thread;
  Server() {
    add_routes(router);
    server = std::make_unique<HttpServer>(io, "127.0.0.1", 0, router);
    thread = std::thread([this] { io.run(); });
  }
  ~Server() {
    boost::asio::post(io, [this] {
      server->stop();
      io.stop();
    });
    thread.join();
  }
  ClientResponse req(const std::string& method, const std::string& target, const std::string& body = "") {
    Endpoint e;
    e.port = server->port();
    return http_request(e, method, target, body);
  }
  void still_serving(const std::string& after) {
    const auto r = req("GET", "/api/hello");
    EXPECT_EQ(r.status, 200) << "after " << after;
  }
};

std::string error_of(const ClientResponse& r) {
  // Every answer, error or not, is JSON that parses: nlohmann::json::parse throws on bad UTF-8.
  return nlohmann::json::parse(r.body).at("error").get<std::string>();
}

}  // namespace

TEST(HostileHttp, InvalidUtf8InPathOrQueryIsA400AndTheServerGoesOn) {
  Server s;
  for (const char* target : {"/api/%ff", "/api/echo/%c3%28", "/api/echo/ok?x=%ed%a0%80", "/api/echo/ok?%fe=1",
                             "/api/echo/%f4%90%80%80"}) {
    const auto r = s.req("GET", target);
    EXPECT_EQ(r.status, 400) << target << ": " << r.body;
    EXPECT_NE(error_of(r).find("not valid UTF-8"), std::string::npos) << target;
    s.still_serving(target);
  }
  // Valid multi-byte text passes untouched.
  const auto r = s.req("GET", "/api/echo/Pfl%C3%BCg?sp%C3%A4t=%E2%9C%93");
  ASSERT_EQ(r.status, 200) << r.body;
  const auto j = nlohmann::json::parse(r.body);
  EXPECT_EQ(j["name"], "Pfl\xC3\xBCg");
  EXPECT_EQ(j["query"]["sp\xC3\xA4t"], "\xE2\x9C\x93");
}

TEST(HostileHttp, NumbersOutOfRangeInABodyAre400sNamingTheField) {
  Server s;
  auto r = s.req("POST", "/api/body", R"({"run": {"depth_setpoint_mm": 1e999}})");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(error_of(r).find("field 'run.depth_setpoint_mm'"), std::string::npos) << r.body;
  r = s.req("POST", "/api/body", R"({"depths": [220, -1e400]})");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(error_of(r).find("field 'depths[1]'"), std::string::npos) << r.body;
  s.still_serving("numbers out of range");
}

TEST(HostileHttp, DeepNestingWithinTheBodyLimitIsRefused) {
  Server s;
  const auto r = s.req("POST", "/api/body", std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_EQ(r.status, 400) << r.body.substr(0, 200);
  EXPECT_NE(error_of(r).find("nested deeper than 64"), std::string::npos);
  // 64 levels are fine.
  const auto ok = s.req("POST", "/api/body", std::string(63, '[') + std::string(63, ']'));
  EXPECT_EQ(ok.status, 200) << ok.body.substr(0, 200);
  s.still_serving("deep nesting");
}

TEST(HostileHttp, InvalidUtf8InABodyIsA400WhoseAnswerIsValidJson) {
  Server s;
  const auto r = s.req("POST", "/api/body", "{\"name\": \"\xff\xfe\"}");
  EXPECT_EQ(r.status, 400);
  EXPECT_TRUE(furrow::is_valid_utf8(r.body));
  EXPECT_NE(error_of(r).find("invalid JSON"), std::string::npos);
  s.still_serving("a body of bad bytes");
}

TEST(HostileHttp, AHandlerThatThrowsGetsA500AndNothingElseChanges) {
  Server s;
  auto r = s.req("GET", "/api/throws");
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(error_of(r), "boom");
  s.still_serving("a handler's runtime_error");
  r = s.req("GET", "/api/type-error");
  EXPECT_EQ(r.status, 500);
  EXPECT_NE(error_of(r).find("type_error"), std::string::npos);
  s.still_serving("a handler's JSON type error");
  // A handler answering a non-UTF-8 string: written with U+FFFD, never a throw in the writer.
  r = s.req("GET", "/api/bad-bytes");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(nlohmann::json::parse(r.body)["name"], "plough \xEF\xBF\xBD share");
}

TEST(HostileHttp, RawBytesGoThroughTheSameParserAndRouter) {
  Router router;
  add_routes(router);
  auto r = respond_to_bytes(router, "GET /api/hello HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.status, 200);
  r = respond_to_bytes(router, "GET /api/%ff HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.status, 400);
  r = respond_to_bytes(router, "POST /api/body HTTP/1.1\r\nHost: x\r\nContent-Length: 8\r\n\r\n{\"a\":1e999}");
  EXPECT_EQ(r.status, 400) << "a body cut at its declared length is invalid JSON";
  r = respond_to_bytes(router, "POST /api/body HTTP/1.1\r\nHost: x\r\nContent-Length: 11\r\n\r\n{\"a\":1e999}");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("field 'a'"), std::string::npos) << r.body;
  r = respond_to_bytes(router, "GARBAGE\r\n\r\n");
  EXPECT_EQ(r.status, 400);
  r = respond_to_bytes(router, "GET /api/throws HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.status, 500);
  r = respond_to_bytes(router, "GET /api/hello HTTP/1.1\r\nHost: x\r\n\r\n", std::string("a-token-of-16-chars"));
  EXPECT_EQ(r.status, 401);
}
