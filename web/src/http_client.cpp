#include "furrow/web/http_client.hpp"

#include <cctype>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "furrow/common/error.hpp"

namespace furrow::web {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

Endpoint Endpoint::parse(const std::string& url) {
  std::string s = url;
  if (s.rfind("http://", 0) == 0) s = s.substr(7);
  while (!s.empty() && s.back() == '/') s.pop_back();
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0) throw Error("'" + url + "': expected http://HOST:PORT");
  Endpoint ep;
  ep.host = s.substr(0, colon);
  try {
    const int p = std::stoi(s.substr(colon + 1));
    if (p <= 0 || p > 65535) throw std::out_of_range("port");
    ep.port = static_cast<unsigned short>(p);
  } catch (const std::exception&) {
    throw Error("'" + url + "': bad port");
  }
  return ep;
}

namespace {
beast::tcp_stream connect(net::io_context& io, const Endpoint& ep, std::chrono::seconds timeout) {
  tcp::resolver resolver(io);
  beast::tcp_stream stream(io);
  beast::error_code ec;
  const auto results = resolver.resolve(ep.host, std::to_string(ep.port), ec);
  if (ec) throw Error(ep.host + ":" + std::to_string(ep.port) + ": " + ec.message());
  stream.expires_after(timeout);
  stream.connect(results, ec);
  if (ec)
    throw Error("cannot reach furrow at http://" + ep.host + ":" + std::to_string(ep.port) + ": " + ec.message() +
                " (is `furrow serve` running?)");
  return stream;
}

http::request<http::string_body> make_request(const Endpoint& ep, const std::string& method, const std::string& target,
                                              const std::string& body, const std::string& content_type = "application/json") {
  http::request<http::string_body> req{http::string_to_verb(method), target, 11};
  req.set(http::field::host, ep.host);
  req.set(http::field::user_agent, "furrow-cli");
  if (ep.token) req.set(http::field::authorization, "Bearer " + *ep.token);
  if (!body.empty()) {
    req.set(http::field::content_type, content_type);
    req.body() = body;
  }
  req.prepare_payload();
  return req;
}
}  // namespace

ClientResponse http_request(const Endpoint& ep, const std::string& method, const std::string& target,
                            const std::string& body, std::chrono::seconds timeout, const std::string& content_type,
                            const std::vector<std::pair<std::string, std::string>>& extra_headers) {
  net::io_context io;
  auto stream = connect(io, ep, timeout);
  auto req = make_request(ep, method, target, body, content_type);
  for (const auto& [k, v] : extra_headers) req.set(k, v);
  beast::error_code ec, write_ec;
  http::write(stream, req, write_ec);
  // A server may answer before the body is all sent (413 after the header) and close: its
  // answer is still worth reading, and says more than the broken pipe does.
  beast::flat_buffer buf;
  // Beast's default response limit is 8 MB; a checkpoint a worker downloads can be more.
  http::response_parser<http::string_body> parser;
  parser.body_limit(std::uint64_t(4) << 30);
  http::read(stream, buf, parser, ec);
  if (ec && write_ec) throw Error("http://" + ep.host + ":" + std::to_string(ep.port) + target + ": write: " + write_ec.message());
  if (ec) throw Error("http://" + ep.host + ":" + std::to_string(ep.port) + target + ": read: " + ec.message());
  auto res = parser.release();
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  ClientResponse out{static_cast<int>(res.result_int()), std::string(res[http::field::content_type]), res.body(), {}};
  for (const auto& f : res) {
    std::string k(f.name_string());
    for (auto& c : k) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    out.headers[k] = std::string(f.value());
  }
  return out;
}

void read_event_stream(const Endpoint& ep, const std::string& target,
                       const std::function<bool(const std::string&, const std::string&)>& on_event,
                       std::chrono::milliseconds max_duration) {
  net::io_context io;
  auto stream = connect(io, ep, std::chrono::seconds(10));
  auto req = make_request(ep, "GET", target, "");
  http::write(stream, req);
  const auto deadline = std::chrono::steady_clock::now() + max_duration;
  std::string data, pending, event;
  char buf[4096];
  bool headers_done = false;
  for (;;) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::steady_clock::duration::zero()) return;
    stream.expires_after(std::chrono::duration_cast<std::chrono::milliseconds>(left));
    beast::error_code ec;
    const std::size_t n = stream.read_some(net::buffer(buf), ec);
    if (ec) return;  // closed, or the time is up
    pending.append(buf, n);
    if (!headers_done) {
      const auto end = pending.find("\r\n\r\n");
      if (end == std::string::npos) continue;
      if (pending.rfind("HTTP/1.1 200", 0) != 0)
        throw Error("http://" + ep.host + ":" + std::to_string(ep.port) + target + ": " + pending.substr(0, pending.find('\r')));
      pending.erase(0, end + 4);
      headers_done = true;
    }
    std::size_t nl;
    while ((nl = pending.find('\n')) != std::string::npos) {
      std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) {
        if (!data.empty() && !on_event(event, data)) return;
        data.clear();
        event.clear();
      } else if (line.rfind("data: ", 0) == 0) {
        if (!data.empty()) data += '\n';
        data += line.substr(6);
      } else if (line.rfind("event: ", 0) == 0) {
        event = line.substr(7);
      }
    }
  }
}

}  // namespace furrow::web
