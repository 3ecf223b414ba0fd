#pragma once
// The logger's output to InfluxDB, in line protocol over HTTP (docs/config.md, "influxdb"):
// the v2 write API (POST /api/v2/write?org=&bucket=&precision=us, "Authorization: Token ...")
// or the v1 one (POST /write?db=&precision=u, a user and password as HTTP Basic auth) that
// InfluxDB 1.x (Debian 12 packages 1.6) and most compatible stores take. Three measurements,
// times in UTC microseconds, each line with the section's static tags (here site=north-field):
//   furrow_sample,run=3,depth_mm=220,repeat=1,name=220\ mm\ #1,site=north-field seq=17i,t_s=0.034,
//                 draft_n=4211.5,vertical_n=-812,lateral_n=3.1,top_link_n=1020.1,left_pin_n=2110.7,
//                 right_pin_n=2102.2 1766336400034000
//   furrow_event,kind=run_started,run=3,site=north-field depth_mm=220,speed_mps=1,repeat=1i 1766336400000000
//   furrow_decode,site=north-field link_state="up",bytes_in=81234i,...,bytes_per_s=2400 1766336401000000
// The calls only queue lines; a thread of the sink's own posts them in batches, retries what a
// server could not take (unreachable, 5xx, 429, 401/403/404) with backoff and drops what it
// rejects as malformed (400, 413, 422: counted as rejected, the reason in last_error). A 401
// or 403 is named as refused credentials, in last_error and on stderr.
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "furrow/outputs/output.hpp"

namespace furrow {
class JsonObject;
}

namespace furrow::outputs {

struct InfluxSinkConfig {
  std::string host = "127.0.0.1";
  int port = 8086;
  std::string api = "v2";          // "v2" (org, bucket, token) or "v1" (db)
  std::string org, bucket, db;
  std::string token;               // read from a file or the environment, never the command line
  std::string token_file;          // where read_secrets() reads it (below)
  std::string username;            // v1: HTTP Basic auth with the password
  std::string password;            // as the token, never in the config itself
  std::string password_file;
  StaticTags tags;
  std::size_t queue_limit = 100000;  // lines
  std::size_t batch_lines = 5000;
  double retry_initial_s = 1, retry_max_s = 30;
  std::string write_target() const;  // e.g. /api/v2/write?org=lab&bucket=field&precision=us
  // The daemon's "influxdb" section (docs/config.md): url http://HOST:PORT, org and bucket
  // (v2) or db (v1); throws furrow::Error naming the section and the field. Reads no file.
  static InfluxSinkConfig from_json(const JsonObject& section);
  // The token from token_file, else $CREDENTIALS_DIRECTORY/influx-token, else
  // $FURROW_INFLUX_TOKEN (none: empty); with a username, the password likewise from
  // password_file, influx-password or $FURROW_INFLUX_PASSWORD (none: an error). Throws
  // furrow::Error naming the file or what is missing.
  void read_secrets();
  std::string authorization() const;  // the Authorization header's value, or empty
};

class InfluxSink final : public Output {
 public:
  explicit InfluxSink(InfluxSinkConfig cfg);
  ~InfluxSink() override;
  InfluxSink(const InfluxSink&) = delete;
  InfluxSink& operator=(const InfluxSink&) = delete;

  void samples(const RunContext& run, const std::vector<decoder::Sample>& samples) override;
  void event(const RunEvent& e) override;
  void decode_tick(const DecodeTick& t) override;
  nlohmann::json status() const override;

  // One line each (no newline), as posted; also what the tests parse back. `tags`: the static
  // tags as line_protocol_tags() writes them.
  static std::string sample_line(const RunContext& run, const decoder::Sample& s, const std::string& tags = "");
  static std::string event_line(const RunEvent& e, const std::string& tags = "");
  static std::string decode_line(const DecodeTick& t, const std::string& tags = "");
  static std::string line_protocol_tags(const StaticTags& tags);  // ",k=v,..." escaped

 private:
  void send_loop();
  // Posts one body; returns the HTTP status (0: no answer) and fills `error` when not 2xx.
  int post(const std::string& body, std::string& error);

  InfluxSinkConfig cfg_;
  SendQueue<std::string> queue_;
  std::atomic<bool> reachable_{false};
  mutable std::mutex mutex_;  // the counters and error below
  std::uint64_t written_ = 0, rejected_ = 0, posts_ = 0, retries_ = 0;
  std::string last_error_;
  std::string logged_;  // what stderr was last told (detail::log_change)
  std::string tags_;    // line_protocol_tags(cfg_.tags)
  std::thread sender_;
};

// Line protocol's escaping: measurement (commas, spaces), tag keys/values and field keys
// (commas, equals signs, spaces), string field values (quotes, backslashes).
std::string influx_escape_key(const std::string& s);
std::string influx_string_field(const std::string& s);

}  // namespace furrow::outputs
