#include "furrow/web/http_server.hpp"

#include <array>
#include <limits>

#include <cctype>
#include <cstdio>
#include <deque>

#include <sys/resource.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/common/secret.hpp"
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

namespace {
std::size_t literal_segments(const std::vector<std::string>& segs) {
  std::size_t n = 0;
  for (const auto& s : segs) n += !(s.size() > 2 && s.front() == '{' && s.back() == '}');
  return n;
}
}  // namespace

void Router::add(http::verb method, const std::string& pattern, Handler h) { add(method, pattern, std::move(h), 0); }
void Router::add(http::verb method, const std::string& pattern, Handler h, std::size_t body_limit, HeaderCheck check) {
  auto segs = split_path(pattern);
  const std::size_t literals = literal_segments(segs);
  routes_.push_back({method, std::move(segs), std::move(h), {}, body_limit, std::move(check), literals});
}
void Router::add_stream(const std::string& pattern, StreamHandler h) {
  auto segs = split_path(pattern);
  const std::size_t literals = literal_segments(segs);
  routes_.push_back({http::verb::get, std::move(segs), {}, std::move(h), 0, {}, literals});
}

std::vector<const Router::Route*> Router::matching(const std::vector<std::string>& segs) const {
  std::vector<const Route*> out;
  std::size_t best = 0;
  for (const auto& r : routes_) {
    std::map<std::string, std::string> params;
    if (!match_route(r, segs, params)) continue;
    if (out.empty() || r.literals > best) out.clear(), best = r.literals;
    if (r.literals == best) out.push_back(&r);
  }
  return out;
}

Router::BodyRule Router::body_rule(const Request& req) const {
  for (const Route* r : matching(split_path(req.path)))
    if (r->method == req.method) return {r->body_limit, r->check ? &r->check : nullptr};
  return {};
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
  for (const Route* r : matching(segs)) {
    if (r->method != req.method) {
      m.path_known = true;
      continue;
    }
    std::map<std::string, std::string> params;
    match_route(*r, segs, params);
    req.params = std::move(params);
    if (r->stream) m.stream = &r->stream;
    else m.handler = &r->handler;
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

namespace {
constexpr std::string_view kTokenCookie = "furrow_token";

// A path for a Location header: each segment encoded, empty ones dropped, so that it names a
// page of this server and nothing else ("//host" would be another site).
std::string percent_encoded_path(const std::string& path) {
  std::string out;
  for (const auto& seg : split_path(path)) out += "/" + percent_encoded(seg);
  return out.empty() ? "/" : out;
}

// The value of cookie `name` in a Cookie header ("a=1; furrow_token=x"), percent-decoded.
std::optional<std::string> cookie(const Request& req, std::string_view name) {
  const std::string all = req.header("cookie");
  std::size_t p = 0;
  while (p < all.size()) {
    const auto end = std::min(all.find(';', p), all.size());
    std::string_view kv(all.data() + p, end - p);
    while (!kv.empty() && kv.front() == ' ') kv.remove_prefix(1);
    if (kv.size() > name.size() && kv.substr(0, name.size()) == name && kv[name.size()] == '=')
      return url_decode(std::string(kv.substr(name.size() + 1)), false);
    p = end + 1;
  }
  return std::nullopt;
}

// A page asked for with ?token=: the token goes into a cookie and the browser to the same page
// without it, so that no link, history entry or Referer carries it on.
std::optional<Response> token_to_cookie(const Request& req, const std::string& token) {
  const auto qt = req.query.find("token");
  if (req.method != http::verb::get || qt == req.query.end() || req.path.rfind("/api/", 0) == 0) return std::nullopt;
  std::string location = percent_encoded_path(req.path);
  char sep = '?';
  for (const auto& [k, v] : req.query)
    if (k != "token") location += sep + percent_encoded(k) + "=" + percent_encoded(v), sep = '&';
  Response r = Response::text("", "text/plain", 303);
  r.headers.emplace_back("Location", location);
  r.headers.emplace_back("Set-Cookie", std::string(kTokenCookie) + "=" + percent_encoded(token) +
                                           "; Path=/; HttpOnly; SameSite=Strict");
  r.headers.emplace_back("Cache-Control", "no-store");
  return r;
}
}  // namespace

bool has_token(const Request& req, const std::string& token) {
  bool ok = equal_in_constant_time(req.header("authorization"), "Bearer " + token);
  if (const auto c = cookie(req, kTokenCookie)) ok = equal_in_constant_time(*c, token) || ok;
  if (const auto qt = req.query.find("token"); qt != req.query.end()) ok = equal_in_constant_time(qt->second, token) || ok;
  return ok;
}

Routed route_request(const Router& router, const std::optional<std::string>& token, Request& req) {
  Routed out;
  try {
    if (token) {
      if (!has_token(req, *token)) {
        out.response = Response::error(401, "missing or wrong token");
        out.keep_alive = false;
        return out;
      }
      if (auto r = token_to_cookie(req, *token)) {
        out.response = std::move(*r);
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

// What the server holds and has refused, shared by its sessions (all on the io thread).
struct Counters {
  std::size_t connections = 0, streams = 0;
  std::uint64_t refused_connections = 0, refused_streams = 0, accept_errors = 0;
};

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
  Session(tcp::socket socket, const Router& router, const std::optional<std::string>& token, ServerLimits limits,
          std::shared_ptr<Counters> counters)
      : stream_(std::move(socket)), router_(router), token_(token), limits_(limits),
        ping_(stream_.get_executor()), counters_(std::move(counters)) {
    ++counters_->connections;
  }
  ~Session() { --counters_->connections; }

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
    // Who asks, and whether the route takes this body, are settled on the header: a body is
    // read only for a request that may send it (the token, then the route's own check, such as
    // an upload's lease), and only the upload routes allow a large one.
    std::size_t limit = 0;
    try {
      Request head = request_from_message(parser_->get());
      if (token_ && !has_token(head, *token_)) return refuse_body(Response::error(401, "missing or wrong token"));
      const auto rule = router_.body_rule(head);
      if (rule.check) (*rule.check)(head);
      limit = rule.limit;
    } catch (const HttpError& e) {
      return refuse_body(Response::error(e.status(), e.what()));
    } catch (const std::exception& e) {
      return refuse_body(Response::error(500, std::string("internal error: ") + e.what()));
    }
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
    if (counters_->streams >= limits_.max_event_streams) {
      ++counters_->refused_streams;
      return send(Response::error(503, "too many live streams open (" + std::to_string(limits_.max_event_streams) +
                                           "); close one, or raise http.max_event_streams"),
                  false);
    }
    ++counters_->streams;
    counted_stream_ = true;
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
    // The string being written stays at the front of the queue until its write completes. A
    // client that takes nothing for the write timeout is gone, whatever its socket says.
    stream_.expires_after(limits_.stream_write_timeout);
    net::async_write(stream_, net::buffer(queue_.front()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->stream_.expires_never();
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
    if (counted_stream_) --counters_->streams, counted_stream_ = false;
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
  std::shared_ptr<Counters> counters_;
  bool counted_stream_ = false;
  char scratch_[64];
};

// A connection over the cap: one short answer, then closed. It holds its descriptor only for
// that write.
void refuse_connection(tcp::socket socket, std::size_t cap) {
  auto sock = std::make_shared<tcp::socket>(std::move(socket));
  auto text = std::make_shared<std::string>(
      "HTTP/1.1 503 Service Unavailable\r\nServer: furrow\r\nContent-Type: application/json\r\nConnection: close\r\n"
      "Retry-After: 1\r\nContent-Length: ");
  const std::string body = "{\"error\": \"too many connections (" + std::to_string(cap) + ")\", \"status\": 503}\n";
  *text += std::to_string(body.size()) + "\r\n\r\n" + body;
  net::async_write(*sock, net::buffer(*text), [sock, text](beast::error_code, std::size_t) {
    beast::error_code ignored;
    sock->shutdown(tcp::socket::shutdown_both, ignored);
    sock->close(ignored);
  });
}

void SseStream::send(const std::string& data, const std::string& event) {
  if (!open_) return;
  std::string msg;
  if (!event.empty()) msg += "event: " + event + "\n";
  msg += "data: " + data + "\n\n";
  session_->queue_write(std::move(msg));
}

}  // namespace

ServerLimits resolved_limits(ServerLimits l) {
  if (!l.max_connections) {
    rlimit r{};
    const std::size_t files = ::getrlimit(RLIMIT_NOFILE, &r) == 0 && r.rlim_cur != RLIM_INFINITY ? std::size_t(r.rlim_cur) : 1024;
    // The database (with its WAL and shared memory), the journal, result files, the outputs'
    // sockets and the worker's files keep the first 64.
    l.max_connections = files > 64 + 16 ? files - 64 : 16;
  }
  if (!l.max_event_streams) l.max_event_streams = std::max<std::size_t>(1, l.max_connections / 2);
  l.max_event_streams = std::min(l.max_event_streams, l.max_connections > 1 ? l.max_connections - 1 : 1);
  return l;
}

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
  Impl(net::io_context& io, const Router& r, std::optional<std::string> t, ServerLimits l)
      : io(io), acceptor(io), router(r), token(std::move(t)), limits(resolved_limits(l)), retry(io),
        counters(std::make_shared<Counters>()) {}
  void accept() {
    acceptor.async_accept(net::make_strand(io), [self = shared_from_this()](beast::error_code ec, tcp::socket s) {
      if (ec == net::error::operation_aborted || !self->acceptor.is_open()) return;
      if (ec) {
        // Out of descriptors (EMFILE, ENFILE) or buffers: the pending connection stays in the
        // backlog, and accepting again at once would spin a core. Wait, then try again.
        ++self->counters->accept_errors;
        if (!self->accept_failing)
          std::fprintf(stderr, "furrow serve: cannot accept connections (%s); trying again every 0.25 s\n", ec.message().c_str());
        self->accept_failing = true;
        self->retry.expires_after(std::chrono::milliseconds(250));
        self->retry.async_wait([self](beast::error_code e) {
          if (!e) self->accept();
        });
        return;
      }
      self->accept_failing = false;
      if (self->counters->connections >= self->limits.max_connections) {
        ++self->counters->refused_connections;
        refuse_connection(std::move(s), self->limits.max_connections);
      } else {
        std::make_shared<Session>(std::move(s), self->router, self->token, self->limits, self->counters)->run();
      }
      self->accept();
    });
  }
  net::io_context& io;
  tcp::acceptor acceptor;
  const Router& router;
  std::optional<std::string> token;
  ServerLimits limits;
  net::steady_timer retry;
  std::shared_ptr<Counters> counters;
  bool accept_failing = false;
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
  impl_->retry.cancel();
}

nlohmann::json HttpServer::status() const {
  const auto& c = *impl_->counters;
  return {{"connections", c.connections}, {"max_connections", impl_->limits.max_connections},
          {"event_streams", c.streams}, {"max_event_streams", impl_->limits.max_event_streams},
          {"refused_connections", c.refused_connections}, {"refused_event_streams", c.refused_streams},
          {"accept_errors", c.accept_errors}};
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::string HttpServer::url() const {
  const std::string host = impl_->address.find(':') != std::string::npos ? "[" + impl_->address + "]" : impl_->address;
  return "http://" + host + ":" + std::to_string(port());
}

}  // namespace furrow::web
