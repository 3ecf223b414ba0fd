#pragma once
// A small HTTP/1.1 server on Boost.Beast (1.74): a router of exact and {param} paths, JSON
// errors, request size and time limits, an optional bearer token, and Server-Sent Events.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/http/verb.hpp>
#include <nlohmann/json.hpp>

namespace furrow::web {

namespace http = boost::beast::http;

struct Request {
  http::verb method = http::verb::get;
  std::string target;                           // as received
  std::string path;                             // decoded, without the query
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> params;    // from {name} segments
  std::string body;
  std::string header(const std::string& name) const;
  std::map<std::string, std::string> headers;   // lower-case names
  nlohmann::json json_body() const;             // throws HttpError(400)
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  static Response json(const nlohmann::json& j, int status = 200);
  static Response error(int status, const std::string& message);
  static Response text(std::string body, std::string content_type, int status = 200);
};

// Thrown by handlers for a client error; becomes {"error": message} with the status.
class HttpError : public std::runtime_error {
 public:
  HttpError(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// A Server-Sent Events stream held open by the server; `send` queues one event.
class EventStream {
 public:
  virtual ~EventStream() = default;
  virtual void send(const std::string& data, const std::string& event = "") = 0;
  virtual bool open() const = 0;
  // Called once when the client goes away.
  virtual void on_close(std::function<void()> fn) = 0;
};

using Handler = std::function<Response(const Request&)>;
// Looks at a request's line and headers before a byte of its body is read (an upload's lease,
// say), and throws HttpError to refuse it: what a route will not take is never received.
using HeaderCheck = std::function<void(const Request&)>;
using StreamHandler = std::function<void(const Request&, std::shared_ptr<EventStream>)>;

class Router {
 public:
  void add(http::verb method, const std::string& pattern, Handler h);
  // A route that takes bodies up to `body_limit` bytes (uploads), read with a longer deadline,
  // once `check` (if any) has passed on the request's header.
  void add(http::verb method, const std::string& pattern, Handler h, std::size_t body_limit, HeaderCheck check = {});
  // What the route a request names allows for its body: its limit (0: the server's default)
  // and its header check.
  struct BodyRule {
    std::size_t limit = 0;
    const HeaderCheck* check = nullptr;
  };
  BodyRule body_rule(const Request& header_only) const;
  void add_stream(const std::string& pattern, StreamHandler h);  // GET only
  struct Match {
    const Handler* handler = nullptr;
    const StreamHandler* stream = nullptr;
    bool path_known = false;  // the path exists with another method: 405
  };
  Match match(Request& req) const;

 private:
  struct Route {
    http::verb method;
    std::vector<std::string> segments;
    Handler handler;
    StreamHandler stream;
    std::size_t body_limit = 0;
    HeaderCheck check;
    std::size_t literals = 0;  // segments that are not {param}: the more, the more specific
  };
  static bool match_route(const Route& r, const std::vector<std::string>& segs, std::map<std::string, std::string>& params);
  // The routes whose pattern matches the path, only the most specific kind of them: /api/jobs/claim
  // is not /api/jobs/{id} with id "claim", whatever the method.
  std::vector<const Route*> matching(const std::vector<std::string>& segs) const;
  std::vector<Route> routes_;
};

struct ServerLimits {
  std::size_t max_body_bytes = 1 << 20;
  std::size_t max_header_bytes = 16 << 10;
  std::chrono::seconds request_timeout{10};  // a request must arrive whole within this
  std::chrono::seconds upload_timeout{600};  // ... or, on a route with a body limit of its own, this
  // Connections held at once (more are answered 503 and closed), and of them event streams;
  // 0: from the file limit (RLIMIT_NOFILE): all but 64 descriptors, and half of that.
  std::size_t max_connections = 0;
  std::size_t max_event_streams = 0;
  // An event stream whose client has not taken a write for this long is closed.
  std::chrono::seconds stream_write_timeout{30};
};
// The limits with their zeros replaced by what the file limit allows.
ServerLimits resolved_limits(ServerLimits limits);

// Whether a request carries the token: "Authorization: Bearer TOKEN", the cookie the server
// set (furrow_token), or ?token= (a browser's first visit). Compared in constant time.
bool has_token(const Request& req, const std::string& token);

// What the router makes of one request: an answer, or the event stream to start.
struct Routed {
  Response response;
  const StreamHandler* stream = nullptr;
  bool keep_alive = true;  // false when the answer should close the connection (a bad token)
};
// Checks the token and the path, routes, and calls the handler; every exception a handler
// throws becomes an answer (HttpError its status, anything else 500), so a request can never
// take the server down.
Routed route_request(const Router& router, const std::optional<std::string>& token, Request& req);

// One whole request as raw bytes, through Beast's parser with `limits`, the same conversion to a
// Request and the same route_request as a connection uses (an event stream is not started).
// For the fuzzer and tests of what a byte can do.
Response respond_to_bytes(const Router& router, std::string_view bytes, const std::optional<std::string>& token = {},
                          ServerLimits limits = {});

class HttpServer {
 public:
  HttpServer(boost::asio::io_context& io, const std::string& address, unsigned short port, const Router& router,
             std::optional<std::string> token = std::nullopt, ServerLimits limits = {});
  ~HttpServer();
  unsigned short port() const;
  std::string url() const;
  void stop();
  // What the server holds now, and what it has refused (for /api/status).
  nlohmann::json status() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// Percent-decoding for paths and query values; "+" is a space only in queries.
std::string url_decode(const std::string& s, bool query);

}  // namespace furrow::web
