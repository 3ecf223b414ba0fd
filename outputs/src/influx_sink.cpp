#include "furrow/outputs/influx_sink.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/common/text.hpp"
#include "output_kinds.hpp"
#include "output_support.hpp"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <memory>
#include <tuple>

namespace furrow::outputs {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;

namespace {

std::string escaped(const std::string& s, const char* specials) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    if (c == '\n' || c == '\r') {  // a line break would end the line: never part of a key or string
      out += ' ';
      continue;
    }
    if (std::strchr(specials, c)) out += '\\';
    out += c;
  }
  return out;
}

// A float field, left out when it is not a number (line protocol has no NaN).
void float_field(std::string& out, const char* key, double v) {
  if (!std::isfinite(v)) return;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%s=%.9g", out.empty() || out.back() == ' ' ? "" : ",", key, v);
  out += buf;
}

void integer_field(std::string& out, const std::string& key, long long v) {
  out += (out.empty() || out.back() == ' ') ? "" : ",";
  out += influx_escape_key(key) + "=" + std::to_string(v) + "i";
}

// Fields from a JSON object: integers as integers, numbers, booleans, strings; nulls left out,
// anything nested as its JSON text.
void json_fields(std::string& out, const nlohmann::json& j) {
  for (const auto& [key, v] : j.items()) {
    if (v.is_null()) continue;
    if (v.is_number_integer()) {
      integer_field(out, key, v.get<long long>());
    } else if (v.is_number()) {
      if (std::isfinite(v.get<double>())) float_field(out, influx_escape_key(key).c_str(), v.get<double>());
    } else {
      out += (out.back() == ' ') ? "" : ",";
      out += influx_escape_key(key) + "=" +
             (v.is_boolean() ? std::string(v.get<bool>() ? "true" : "false")
                             : influx_string_field(v.is_string() ? v.get<std::string>() : v.dump()));
    }
  }
}

std::string base64(const std::string& in) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, in.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? static_cast<unsigned char>(in[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kDigits[(v >> (18 - 6 * k)) & 0x3f] : '=';
  }
  return out;
}

// A run's name as a tag value: escaped, and a backslash (which line protocol cannot always
// write unambiguously before a separator) made a slash; run_started's field keeps the name as is.
std::string name_tag(const std::string& name) {
  std::string s = name;
  std::replace(s.begin(), s.end(), '\\', '/');
  return influx_escape_key(s);
}

// "http://HOST:PORT" -> host and port; `fail` is called with what is wrong.
template <class Fail>
std::pair<std::string, int> parse_http_url(const std::string& url, Fail fail) {
  if (url.rfind("https://", 0) == 0) fail("https is not supported: point it at an http listener (a local proxy for TLS)");
  if (url.rfind("http://", 0) != 0) fail("expected http://HOST:PORT, got '" + url + "'");
  std::string rest = url.substr(7);
  while (!rest.empty() && rest.back() == '/') rest.pop_back();
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || rest.find('/') != std::string::npos)
    fail("expected http://HOST:PORT, got '" + url + "'");
  int port = 0;
  try {
    port = std::stoi(rest.substr(colon + 1));
  } catch (const std::exception&) {
  }
  if (port <= 0 || port > 65535) fail("bad port in '" + url + "'");
  return {rest.substr(0, colon), port};
}

}  // namespace

std::string influx_escape_key(const std::string& s) { return escaped(s, ", ="); }
std::string influx_string_field(const std::string& s) { return "\"" + escaped(s, "\"\\") + "\""; }

std::string InfluxSinkConfig::write_target() const {
  if (api == "v1") return "/write?db=" + percent_encoded(db) + "&precision=u";
  return "/api/v2/write?org=" + percent_encoded(org) + "&bucket=" + percent_encoded(bucket) + "&precision=us";
}

std::string InfluxSink::line_protocol_tags(const StaticTags& tags) {
  std::string out;
  for (const auto& [key, value] : tags) out += "," + influx_escape_key(key) + "=" + influx_escape_key(value);
  return out;
}

std::string InfluxSink::sample_line(const RunContext& run, const decoder::Sample& s, const std::string& tags) {
  char head[96];
  std::snprintf(head, sizeof head, "furrow_sample,run=%lld,depth_mm=%g,repeat=%d", static_cast<long long>(run.id),
                run.depth_setpoint_mm, run.repeat);
  std::string out = head;
  if (!run.name.empty()) out += ",name=" + name_tag(run.name);
  out += tags;
  out += ' ';
  integer_field(out, "seq", static_cast<long long>(s.seq));
  float_field(out, "t_s", s.t_s);
  float_field(out, "draft_n", s.draft_n);
  float_field(out, "vertical_n", s.vertical_n);
  float_field(out, "lateral_n", s.lateral_n);
  float_field(out, "top_link_n", s.force_n[0]);
  float_field(out, "left_pin_n", s.force_n[1]);
  float_field(out, "right_pin_n", s.force_n[2]);
  // The run's start (ms) plus the sample's run time, as the HDF5 export's t_utc_us.
  const auto t_us = run.started_unix_us + static_cast<std::int64_t>(std::llround(s.t_s * 1e6));
  out += " " + std::to_string(t_us);
  return out;
}

std::string InfluxSink::event_line(const RunEvent& e, const std::string& tags) {
  std::string out = "furrow_event,kind=" + influx_escape_key(e.kind);
  if (e.run_id) out += ",run=" + std::to_string(*e.run_id);
  out += tags;
  out += ' ';
  const auto before = out.size();
  json_fields(out, e.fields);
  if (out.size() == before) out += "count=1i";  // a point needs a field
  out += " " + std::to_string(e.unix_us);
  return out;
}

std::string InfluxSink::decode_line(const DecodeTick& t, const std::string& tags) {
  // The link's state is a field: as a tag it split the counters into a series per state.
  std::string out = "furrow_decode" + tags + " link_state=" + influx_string_field(t.link_state.empty() ? "none" : t.link_state);
  json_fields(out, t.counters.to_json());
  float_field(out, "bytes_per_s", t.bytes_per_s);
  float_field(out, "frames_per_s", t.frames_per_s);
  if (t.open_run) integer_field(out, "open_run", *t.open_run);
  out += " " + std::to_string(t.unix_us);
  return out;
}

InfluxSink::InfluxSink(InfluxSinkConfig cfg)
    : cfg_(std::move(cfg)), queue_(cfg_.queue_limit), tags_(line_protocol_tags(cfg_.tags)) {
  sender_ = std::thread([this] { send_loop(); });
}

InfluxSink::~InfluxSink() {
  queue_.stop();
  if (sender_.joinable()) sender_.join();
}

void InfluxSink::samples(const RunContext& run, const std::vector<decoder::Sample>& samples) {
  for (const auto& s : samples) queue_.push(sample_line(run, s, tags_));
}
void InfluxSink::event(const RunEvent& e) { queue_.push(event_line(e, tags_)); }
void InfluxSink::decode_tick(const DecodeTick& t) { queue_.push(decode_line(t, tags_)); }

int InfluxSink::post(const std::string& body, std::string& error) {
  // Asynchronous operations on a private io_context, so that every step has a deadline (a
  // server that accepts and never answers must not hang the sender).
  net::io_context io;
  net::ip::tcp::resolver resolver(io);
  beast::tcp_stream stream(io);
  http::request<http::string_body> req{http::verb::post, cfg_.write_target(), 11};
  req.set(http::field::host, cfg_.host + ":" + std::to_string(cfg_.port));
  req.set(http::field::user_agent, "furrow");
  req.set(http::field::content_type, "text/plain; charset=utf-8");
  if (const auto auth = cfg_.authorization(); !auth.empty()) req.set(http::field::authorization, auth);
  req.body() = body;
  req.prepare_payload();
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  beast::error_code failed;
  const std::string where = "http://" + cfg_.host + ":" + std::to_string(cfg_.port);
  resolver.async_resolve(cfg_.host, std::to_string(cfg_.port), [&](beast::error_code ec, net::ip::tcp::resolver::results_type r) {
    if (ec) return void(failed = ec);
    stream.expires_after(std::chrono::seconds(10));
    stream.async_connect(r, [&](beast::error_code ec2, const auto&) {
      if (ec2) return void(failed = ec2);
      stream.expires_after(std::chrono::seconds(30));
      http::async_write(stream, req, [&](beast::error_code ec3, std::size_t) {
        if (ec3) return void(failed = ec3);
        http::async_read(stream, buffer, res, [&](beast::error_code ec4, std::size_t) {
          if (ec4) failed = ec4;
        });
      });
    });
  });
  io.run();
  if (failed) {
    error = where + ": " + failed.message();
    return 0;
  }
  beast::error_code ignored;
  stream.socket().shutdown(net::ip::tcp::socket::shutdown_both, ignored);
  const int status = static_cast<int>(res.result_int());
  if (status < 200 || status >= 300) error = where + cfg_.write_target() + ": HTTP " + std::to_string(status) + ": " + res.body().substr(0, 300);
  if (status == 401 || status == 403) {
    // Named as what it is: no retry will help until the credentials or the grants change.
    const std::string hint = !cfg_.username.empty() ? "check username '" + cfg_.username + "', its password and its WRITE grant on db '" + cfg_.db + "'"
                             : !cfg_.token.empty()  ? "check the token and its write permission on the bucket"
                                                    : "the server wants credentials: username and password_file (v1) or token_file (v2)";
    error = "InfluxDB refused the credentials (" + std::to_string(status) + ": " + res.body().substr(0, 200) + "): " + hint +
            "; retried every " + std::to_string(static_cast<int>(cfg_.retry_max_s)) + " s";
  }
  return status;
}

void InfluxSink::send_loop() {
  double backoff_s = cfg_.retry_initial_s;
  while (!queue_.stopping()) {
    auto lines = queue_.take(cfg_.batch_lines, std::chrono::milliseconds(500), [] { return true; });
    if (lines.empty()) continue;
    std::string body;
    for (const auto& l : lines) (body += l) += '\n';
    std::string error;
    const int status = post(body, error);
    bool retry = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++posts_;
      if (status >= 200 && status < 300) {
        written_ += lines.size();
        reachable_ = true;
        last_error_.clear();  // the server takes the lines again: an earlier failure is past
        detail::log_change("influxdb", logged_, last_error_, "writing to http://" + cfg_.host + ":" + std::to_string(cfg_.port));
        backoff_s = cfg_.retry_initial_s;
        continue;
      }
      last_error_ = error;
      detail::log_change("influxdb", logged_, last_error_);
      if (status == 400 || status == 413 || status == 422) {
        // The server read the batch and will never take it as it is: sending it again cannot help.
        reachable_ = true;
        rejected_ += lines.size();
        continue;
      }
      reachable_ = status != 0;
      ++retries_;
      retry = true;
      // Refused credentials are not a passing failure: the longest wait at once, not 1 s, 2 s, ...
      if (status == 401 || status == 403) backoff_s = cfg_.retry_max_s;
    }
    if (!retry) continue;
    queue_.put_back(std::move(lines));
    // Wait before the next try, awake to a stop.
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(backoff_s);
    while (!queue_.stopping() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    backoff_s = std::min(backoff_s * 2, cfg_.retry_max_s);
  }
}

nlohmann::json InfluxSink::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"url", "http://" + cfg_.host + ":" + std::to_string(cfg_.port) + cfg_.write_target()},
          {"api", cfg_.api},
          {"auth", !cfg_.username.empty() ? "basic" : !cfg_.token.empty() ? "token" : "none"},
          {"connected", reachable_.load()},
          {"queued", queue_.size()},
          {"written", written_},
          {"rejected", rejected_},
          {"dropped", queue_.dropped()},
          {"posts", posts_},
          {"retries", retries_},
          {"last_error", last_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_error_)}};
}

InfluxSinkConfig InfluxSinkConfig::from_json(const JsonObject& x) {
  detail::refuse_inline_secret(x, "token", "name a file with token_file, or use $CREDENTIALS_DIRECTORY/influx-token or $FURROW_INFLUX_TOKEN");
  detail::refuse_inline_secret(x, "password",
                               "name a file with password_file, or use $CREDENTIALS_DIRECTORY/influx-password or $FURROW_INFLUX_PASSWORD");
  x.only({"url", "api", "org", "bucket", "db", "token_file", "username", "password_file", "tags", "queue_limit", "batch_lines"});
  InfluxSinkConfig q;
  std::tie(q.host, q.port) = parse_http_url(x.string("url"), [&](const std::string& what) { x.fail("url", what); });
  q.api = x.string_or("api", q.api);
  if (q.api != "v1" && q.api != "v2") x.fail("api", "must be \"v2\" (org, bucket) or \"v1\" (db)");
  q.org = x.string_or("org", "");
  q.bucket = x.string_or("bucket", "");
  q.db = x.string_or("db", "");
  if (q.api == "v2" && (q.org.empty() || q.bucket.empty())) x.fail(q.org.empty() ? "org" : "bucket", "is needed by the v2 write API");
  if (q.api == "v1" && q.db.empty()) x.fail("db", "is needed by the v1 write API");
  q.token_file = x.string_or("token_file", "");
  q.username = x.string_or("username", "");
  q.password_file = x.string_or("password_file", "");
  for (const char* key : {"token_file", "username", "password_file"})
    if (x.has(key) && x.string(key).empty()) x.fail(key, "must not be empty (leave it out for none)");
  if (q.username.find(':') != std::string::npos) x.fail("username", "cannot hold a ':' (HTTP Basic auth ends the name there)");
  if (!q.username.empty() && q.api != "v1") x.fail("username", "is for the v1 API (InfluxDB 1.x); v2 takes a token (token_file)");
  if (!q.username.empty() && !q.token_file.empty()) x.fail("token_file", "cannot go with username: sign in with one or the other");
  if (!q.password_file.empty() && q.username.empty()) x.fail("password_file", "needs a username");
  q.tags = detail::read_static_tags(x);
  q.queue_limit = std::size_t(x.integer_in("queue_limit", static_cast<long long>(q.queue_limit), 1, 100'000'000));
  q.batch_lines = std::size_t(x.integer_in("batch_lines", static_cast<long long>(q.batch_lines), 1, 1'000'000));
  return q;
}

void InfluxSinkConfig::read_secrets() {
  if (!username.empty()) {
    const auto p = detail::read_output_secret(password_file, "influx-password", "FURROW_INFLUX_PASSWORD",
                                              "the InfluxDB password (influxdb.password_file)");
    if (!p)
      throw Error("influxdb: username '" + username +
                  "' needs a password: password_file, $CREDENTIALS_DIRECTORY/influx-password or $FURROW_INFLUX_PASSWORD");
    password = *p;
    return;  // Basic auth: no token besides
  }
  token = detail::read_output_secret(token_file, "influx-token", "FURROW_INFLUX_TOKEN", "the InfluxDB token (influxdb.token_file)")
              .value_or("");
}

std::string InfluxSinkConfig::authorization() const {
  // Basic auth keeps the password out of the URL, and so out of proxies' and servers' logs.
  if (!username.empty()) return "Basic " + base64(username + ":" + password);
  if (!token.empty()) return "Token " + token;
  return "";
}

namespace detail {
void check_influx_output(const JsonObject& section) { (void)InfluxSinkConfig::from_json(section); }
std::unique_ptr<Output> make_influx_output(const JsonObject& section) {
  auto cfg = InfluxSinkConfig::from_json(section);
  cfg.read_secrets();
  return std::make_unique<InfluxSink>(std::move(cfg));
}
}  // namespace detail

}  // namespace furrow::outputs
