#include "furrow/outputs/influx_sink.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "furrow/common/json_file.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/common/text.hpp"
#include "output_kinds.hpp"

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

std::string InfluxSink::sample_line(const RunContext& run, const decoder::Sample& s) {
  char tags[96];
  std::snprintf(tags, sizeof tags, "furrow_sample,run=%lld,depth_mm=%g ", static_cast<long long>(run.id), run.depth_setpoint_mm);
  std::string out = tags;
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

std::string InfluxSink::event_line(const RunEvent& e) {
  std::string out = "furrow_event,kind=" + influx_escape_key(e.kind);
  if (e.run_id) out += ",run=" + std::to_string(*e.run_id);
  out += ' ';
  const auto before = out.size();
  json_fields(out, e.fields);
  if (out.size() == before) out += "count=1i";  // a point needs a field
  out += " " + std::to_string(e.unix_us);
  return out;
}

std::string InfluxSink::decode_line(const DecodeTick& t) {
  std::string out = "furrow_decode,link=" + influx_escape_key(t.link_state.empty() ? "none" : t.link_state) + " ";
  json_fields(out, t.counters.to_json());
  float_field(out, "bytes_per_s", t.bytes_per_s);
  float_field(out, "frames_per_s", t.frames_per_s);
  if (t.open_run) integer_field(out, "open_run", *t.open_run);
  out += " " + std::to_string(t.unix_us);
  return out;
}

InfluxSink::InfluxSink(InfluxSinkConfig cfg) : cfg_(std::move(cfg)), queue_(cfg_.queue_limit) {
  sender_ = std::thread([this] { send_loop(); });
}

InfluxSink::~InfluxSink() {
  queue_.stop();
  if (sender_.joinable()) sender_.join();
}

void InfluxSink::samples(const RunContext& run, const std::vector<decoder::Sample>& samples) {
  for (const auto& s : samples) queue_.push(sample_line(run, s));
}
void InfluxSink::event(const RunEvent& e) { queue_.push(event_line(e)); }
void InfluxSink::decode_tick(const DecodeTick& t) { queue_.push(decode_line(t)); }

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
  if (!cfg_.token.empty()) req.set(http::field::authorization, "Token " + cfg_.token);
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
        backoff_s = cfg_.retry_initial_s;
        continue;
      }
      last_error_ = error;
      if (status == 400 || status == 413 || status == 422) {
        // The server read the batch and will never take it as it is: sending it again cannot help.
        reachable_ = true;
        rejected_ += lines.size();
        continue;
      }
      reachable_ = status != 0;
      ++retries_;
      retry = true;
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
  x.only({"url", "api", "org", "bucket", "db", "token_file", "queue_limit", "batch_lines"});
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
  q.queue_limit = std::size_t(x.integer_in("queue_limit", static_cast<long long>(q.queue_limit), 1, 100'000'000));
  q.batch_lines = std::size_t(x.integer_in("batch_lines", static_cast<long long>(q.batch_lines), 1, 1'000'000));
  return q;
}

void InfluxSinkConfig::read_token() {
  token = read_secret(token_file, "FURROW_INFLUX_TOKEN", "the InfluxDB token (influxdb.token_file)").value_or("");
}

namespace detail {
void check_influx_output(const JsonObject& section) { (void)InfluxSinkConfig::from_json(section); }
std::unique_ptr<Output> make_influx_output(const JsonObject& section) {
  auto cfg = InfluxSinkConfig::from_json(section);
  cfg.read_token();
  return std::make_unique<InfluxSink>(std::move(cfg));
}
}  // namespace detail

}  // namespace furrow::outputs
