#include "furrow/web/http_server.hpp"

#include <array>
#include <limits>

#include <cctype>
#include <cstdio>
#include <deque>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/common/text.hpp"

namespace furrow::web {

namespace beast = boost::beast;
namespace net = boost::asio;
using tcp = net::ip::tcp;

std::string url_decode(const std::string& s, bool query) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else if (c == '+' && query) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string Request::header(const std::string& name) const {
  std::string k;
  for (char c : name) k += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  auto it = headers.find(k);
  return it == headers.end() ? "" : it->second;
}

nlohmann::json Request::json_body() const {
  if (body.empty()) return nlohmann::json::object();
  try {
    return parse_json_text(body, "body");
  } catch (const Error& e) {
    throw HttpError(400, e.what());
  }
}

Response Response::json(const nlohmann::json& j, int status) {
  Response r;
  r.status = status;
  r.body = dump_json(j, 2);  // never throws, whatever text a handler put in
  r.body += '\n';
  return r;
}
Response Response::error(int status, const std::string& message) {
  return json({{"error", to_valid_utf8(message)}, {"status", status}}, status);
}
Response Response::text(std::string body, std::string content_type, int status) {
  Response r;
  r.status = status;
  r.content_type = std::move(content_type);
  r.body = std::move(body);
  return r;
}

namespace {
std::vector<std::string> split_path(const std::string& p) {
  std::vector<std::string> segs;
  std::string cur;
  for (char c : p) {
    if (c == '/') {
      if (!cur.empty()) segs.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) segs.push_back(cur);
  return segs;
}
}  // namespace

void Router::add(http::verb method, const std::string& pattern, Handler h) {
  routes_.push_back({method, split_path(pattern), std::move(h), {}});
}
void Router::add(http::verb method, const std::string& pattern, Handler h, std::size_t body_limit) {
  routes_.push_back({method, split_path(pattern), std::move(h), {}, body_limit});
}
std::size_t Router::body_limit_for(http::verb method, std::string_view target) const {
  const auto segs = split_path(url_decode(std::string(target.substr(0, target.find('?'))), false));
  for (const auto& r : routes_) {
    std::map<std::string, std::string> params;
    if (r.method == method && match_route(r, segs, params)) return r.body_limit;
  }
  return 0;
}
void Router::add_stream(const std::string& pattern, StreamHandler h) {
  routes_.push_back({http::verb::get, split_path(pattern), {}, std::move(h)});
}

bool Router::match_route(const Route& r, const std::vector<std::string>& segs, std::map<std::string, std::string>& params) {
  if (r.segments.size() != segs.size()) return false;
  std::map<std::string, std::string> p;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto& pat = r.segments[i];
    if (pat.size() > 2 && pat.front() == '{' && pat.back() == '}') p[pat.substr(1, pat.size() - 2)] = segs[i];
    else if (pat != segs[i]) return false;
  }
  params = std::move(p);
  return true;
}

Router::Match Router::match(Request& req) const {
  Match m;
  const auto segs = split_path(req.path);
  for (const auto& r : routes_) {
    std::map<std::string, std::string> params;
    if (!match_route(r, segs, params)) continue;
    if (r.method != req.method) {
      m.path_known = true;
      continue;
    }
    req.params = std::move(params);
    if (r.stream) m.stream = &r.stream;
    else m.handler = &r.handler;
    return m;
  }
  return m;
}

namespace {
// The parsed message as a Request (the body is moved out). Throws HttpError(400).
Request request_from_message(http::request<http::string_body>& msg) {
  Request req;
  req.method = msg.method();
  req.target = std::string(msg.target());
  for (const auto& f : msg) {
    std::string k(f.name_string());
    for (auto& c : k) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    req.headers[k] = std::string(f.value());
  }
  req.body = std::move(msg.body());
  const auto q = req.target.find('?');
  req.path = url_decode(req.target.substr(0, q), false);
  // Handlers echo paths and query values in their answers: text that is not UTF-8 stops here.
  if (!is_valid_utf8(req.path)) throw HttpError(400, "path is not valid UTF-8 after percent-decoding");
  if (q != std::string::npos) {
    const std::string qs = req.target.substr(q + 1);
    std::size_t p = 0;
    while (p <= qs.size()) {
      const auto amp = qs.find('&', p);
      const std::string kv = qs.substr(p, amp == std::string::npos ? std::string::npos : amp - p);
      if (!kv.empty()) {
        const auto eq = kv.find('=');
        std::string key = url_decode(kv.substr(0, eq), true);
        std::string value = eq == std::string::npos ? "" : url_decode(kv.substr(eq + 1), true);
        if (!is_valid_utf8(key) || !is_valid_utf8(value))
          throw HttpError(400, "query parameter '" + to_valid_utf8(key) + "' is not valid UTF-8 after percent-decoding");
        req.query[std::move(key)] = std::move(value);
      }
      if (amp == std::string::npos) break;
      p = amp + 1;
    }
  }
  return req;
}
}  // namespace

Routed route_request(const Router& router, const std::optional<std::string>& token, Request& req) {
  Routed out;
  try {
    if (token) {
      const std::string auth = req.header("authorization");
      const auto qt = req.query.find("token");
      const bool ok = auth == "Bearer " + *token || (qt != req.query.end() && qt->second == *token);
      if (!ok) {
        out.response = Response::error(401, "missing or wrong token");
        out.keep_alive = false;
        return out;
      }
    }
    // Nothing is served from the file system, but a path that tries to climb is refused
    // outright rather than matched.
    if (req.path.find("..") != std::string::npos || req.path.find('\0') != std::string::npos || req.path.empty() ||
        req.path[0] != '/') {
      out.response = Response::error(400, "bad path");
      return out;
    }
    const Router::Match m = router.match(req);
    if (m.stream) {
      out.stream = m.stream;
      return out;
    }
    if (!m.handler) {
      out.response = m.path_known ? Response::error(405, "method not allowed for " + req.path)
                                  : Response::error(404, "not found: " + req.path);
      return out;
    }
    out.response = (*m.handler)(req);
  } catch (const HttpError& e) {
    out.response = Response::error(e.status(), e.what());
  } catch (const std::exception& e) {
    // A handler's failure is the request's, never the daemon's.
    out.response = Response::error(500, e.what());
  } catch (...) {
    out.response = Response::error(500, "internal error");
  }
  return out;
}

Response respond_to_bytes(const Router& router, std::string_view bytes, const std::optional<std::string>& token,
                          ServerLimits limits) {
  http::request_parser<http::string_body> parser;
  parser.body_limit(limits.max_body_bytes);
  parser.header_limit(static_cast<std::uint32_t>(limits.max_header_bytes));
  parser.eager(true);
  beast::error_code ec;
  std::size_t used = 0;
  while (used < bytes.size() && !parser.is_done()) {
    const std::size_t n = parser.put(net::buffer(bytes.data() + used, bytes.size() - used), ec);
    if (ec == http::error::need_more) {
      ec = {};
      break;
    }
    if (ec) break;
    if (n == 0) break;
    used += n;
  }
  if (!ec && !parser.is_done()) parser.put_eof(ec);
  if (ec == http::error::body_limit) return Response::error(413, "request body too large");
  if (ec == http::error::header_limit) return Response::error(431, "request headers too large");
  if (ec || !parser.is_done()) return Response::error(400, "bad request: " + (ec ? ec.message() : std::string("incomplete")));
  try {
    Request req = request_from_message(parser.get());
    Routed r = route_request(router, token, req);
    if (r.stream) return Response::text(": event stream\n\n", "text/event-stream");
    return std::move(r.response);
  } catch (const HttpError& e) {
    return Response::error(e.status(), e.what());
  }
}

namespace {

class Session;

class SseStream : public EventStream, public std::enable_shared_from_this<SseStream> {
 public:
  explicit SseStream(std::shared_ptr<Session> s) : session_(std::move(s)) {}
  void send(const std::string& data, const std::string& event) override;
  bool open() const override { return open_; }
  void on_close(std::function<void()> fn) override { on_close_ = std::move(fn); }
  void closed() {
    if (!open_) return;
    open_ = false;
    if (on_close_) {
      auto fn = std::move(on_close_);
      fn();
    }
  }

 private:
  std::shared_ptr<Session> session_;
  bool open_ = true;
  std::function<void()> on_close_;
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, const Router& router, const std::optional<std::string>& token, ServerLimits limits)
      : stream_(std::move(socket)), router_(router), token_(token), limits_(limits),
        ping_(stream_.get_executor()) {}

  void run() { net::dispatch(stream_.get_executor(), beast::bind_front_handler(&Session::do_read, shared_from_this())); }

  // SSE writes: queued so that one write is in flight at a time.
  void queue_write(std::string s) {
    if (!sse_ || !sse_->open()) return;
    // A client that stops reading must not make the daemon hold its events forever.
    if (queue_.size() > 1000) {
      close_sse();
      return;
    }
    queue_.push_back(std::move(s));
    if (queue_.size() == 1) write_next();
  }

 private:
  void do_read() {
    parser_.emplace();
    // The header first: an upload route allows a larger body, and longer to send it. Beast
    // checks a Content-Length against the limit as the header ends, so the limit is set, and
    // checked, once the route is known.
    // (Not boost::none: Beast 1.74 compares the length with the optional, and none loses.)
    parser_->body_limit(std::numeric_limits<std::uint64_t>::max());
    parser_->header_limit(static_cast<std::uint32_t>(limits_.max_header_bytes));
    stream_.expires_after(limits_.request_timeout);
    http::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&Session::on_header, shared_from_this()));
  }

  void on_header(beast::error_code ec, std::size_t n) {
    if (ec) return on_read(ec, n);
    const auto& h = parser_->get();
    const auto target = h.target();
    std::size_t limit = router_.body_limit_for(h.method(), std::string_view(target.data(), target.size()));
    if (limit) stream_.expires_after(limits_.upload_timeout);
    else limit = limits_.max_body_bytes;
    if (const auto length = parser_->content_length(); length && *length > limit)
      return refuse_body(Response::error(413, "request body too large"));
    parser_->body_limit(limit);  // a chunked body is counted as it comes
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) return close();
    if (ec == http::error::body_limit) return send(Response::error(413, "request body too large"), false);
    if (ec == http::error::header_limit) return send(Response::error(431, "request headers too large"), false);
    if (ec == beast::error::timeout) return close();  // slow request: cut off
    if (ec) return send(Response::error(400, "bad request: " + ec.message()), false);

    auto& msg = parser_->get();
    const bool keep_alive = msg.keep_alive();
    // Nothing a request holds may end the session's loop, let alone the daemon: whatever is
    // thrown below becomes an answer.
    try {
      Request req = request_from_message(msg);
      Routed r = route_request(router_, token_, req);
      if (r.stream) return start_stream(req, *r.stream);
      send(std::move(r.response), keep_alive && r.keep_alive);
    } catch (const HttpError& e) {
      send(Response::error(e.status(), e.what()), keep_alive);
    } catch (const std::exception& e) {
      send(Response::error(500, std::string("internal error: ") + e.what()), false);
    } catch (...) {
      send(Response::error(500, "internal error"), false);
    }
  }

  void send(Response r, bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(r.status), 11);
    res->set(http::field::server, "furrow");
    res->set(http::field::content_type, r.content_type);
    for (auto& [k, v] : r.headers) res->set(k, v);
    res->keep_alive(keep_alive);
    res->body() = std::move(r.body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep_alive](beast::error_code ec, std::size_t) {
      if (ec) return;
      if (!keep_alive) return self->close();
      self->do_read();
    });
  }

  void start_stream(const Request& req, const StreamHandler& h) {
    stream_.expires_never();
    sse_ = std::make_shared<SseStream>(shared_from_this());
    queue_write(
        "HTTP/1.1 200 OK\r\nServer: furrow\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\n"
        "Connection: keep-alive\r\nX-Accel-Buffering: no\r\n\r\n: furrow live stream\n\n");
    h(req, sse_);
    watch_for_close();
    schedule_ping();
  }

  void watch_for_close() {
    // The client sends nothing on an event stream; a read completing means it went away.
    stream_.socket().async_read_some(net::buffer(scratch_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) self->close_sse();
      else self->watch_for_close();
    });
  }

  void schedule_ping() {
    ping_.expires_after(std::chrono::seconds(15));
    ping_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || !self->sse_ || !self->sse_->open()) return;
      self->queue_write(": ping\n\n");
      self->schedule_ping();
    });
  }

  void write_next() {
    // The string being written stays at the front of the queue until its write completes.
    net::async_write(stream_.socket(), net::buffer(queue_.front()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->queue_.pop_front();
      if (ec || !self->sse_) {
        self->queue_.clear();
        return self->close_sse();
      }
      if (!self->queue_.empty()) self->write_next();
    });
  }

 public:
  void close_sse() {
    if (!sse_) return;
    auto s = sse_;
    sse_.reset();  // breaks the Session <-> SseStream cycle
    ping_.cancel();
    // A write in flight still owns the queue's front; its completion empties the queue.
    s->closed();
    close();
  }

 private:
  // An answer sent before the body was read (413): then the body still on its way is read and
  // dropped for a while before the socket closes. Closing at once would make the kernel reset
  // the connection, and a client still sending would lose the answer with it.
  void refuse_body(Response r) {
    auto res = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(r.status), 11);
    res->set(http::field::server, "furrow");
    res->set(http::field::content_type, r.content_type);
    res->keep_alive(false);
    res->body() = std::move(r.body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec) return self->close();
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      self->stream_.expires_after(std::chrono::seconds(10));
      self->drain();
    });
  }
  void drain() {
    auto scratch = std::make_shared<std::array<char, 65536>>();
    stream_.async_read_some(net::buffer(*scratch), [self = shared_from_this(), scratch](beast::error_code ec, std::size_t) {
      if (ec) return self->close();  // the client is done, or the time is up
      self->drain();
    });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.socket().close(ec);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  const Router& router_;
  const std::optional<std::string>& token_;
  ServerLimits limits_;
  std::shared_ptr<SseStream> sse_;
  std::deque<std::string> queue_;
  net::steady_timer ping_;
  char scratch_[64];
};

void SseStream::send(const std::string& data, const std::string& event) {
  if (!open_) return;
  std::string msg;
  if (!event.empty()) msg += "event: " + event + "\n";
  msg += "data: " + data + "\n\n";
  session_->queue_write(std::move(msg));
}

}  // namespace

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
  Impl(net::io_context& io, const Router& r, std::optional<std::string> t, ServerLimits l)
      : io(io), acceptor(io), router(r), token(std::move(t)), limits(l) {}
  void accept() {
    acceptor.async_accept(net::make_strand(io), [self = shared_from_this()](beast::error_code ec, tcp::socket s) {
      if (ec) {
        if (ec == net::error::operation_aborted) return;
      } else {
        std::make_shared<Session>(std::move(s), self->router, self->token, self->limits)->run();
      }
      if (self->acceptor.is_open()) self->accept();
    });
  }
  net::io_context& io;
  tcp::acceptor acceptor;
  const Router& router;
  std::optional<std::string> token;
  ServerLimits limits;
  std::string address;
};

HttpServer::HttpServer(net::io_context& io, const std::string& address, unsigned short port, const Router& router,
                       std::optional<std::string> token, ServerLimits limits)
    : impl_(std::make_shared<Impl>(io, router, std::move(token), limits)) {
  beast::error_code ec;
  const auto addr = net::ip::make_address(address == "localhost" ? "127.0.0.1" : address, ec);
  if (ec) throw std::runtime_error("http address '" + address + "': " + ec.message());
  const tcp::endpoint ep(addr, port);
  impl_->acceptor.open(ep.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(ep, ec);
  if (!ec) impl_->acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("http: cannot listen on " + address + ":" + std::to_string(port) + ": " + ec.message());
  impl_->address = address;
  impl_->accept();
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::stop() {
  beast::error_code ec;
  impl_->acceptor.close(ec);
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::string HttpServer::url() const {
  const std::string host = impl_->address.find(':') != std::string::npos ? "[" + impl_->address + "]" : impl_->address;
  return "http://" + host + ":" + std::to_string(port());
}

}  // namespace furrow::web
