#include "furrow/fieldlog/config.hpp"

#include <arpa/inet.h>

#include <cstdlib>
#include <fstream>
#include <tuple>

#include "furrow/common/json_file.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/common/text.hpp"

namespace furrow::fieldlog {

bool is_loopback_address(const std::string& a) {
  return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

bool is_ip_address(const std::string& a) {
  unsigned char buf[sizeof(in6_addr)];
  return a == "localhost" || ::inet_pton(AF_INET, a.c_str(), buf) == 1 || ::inet_pton(AF_INET6, a.c_str(), buf) == 1;
}

namespace {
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

outputs::InfluxSinkConfig ServeConfig::InfluxOutputConfig::sink_config() const {
  outputs::InfluxSinkConfig s;
  std::tie(s.host, s.port) = parse_http_url(url, [&](const std::string& what) -> void { throw Error("influxdb url: " + what); });
  s.api = api;
  s.org = org;
  s.bucket = bucket;
  s.db = db;
  s.queue_limit = std::size_t(queue_limit);
  s.batch_lines = std::size_t(batch_lines);
  s.token = read_secret(token_file, "FURROW_INFLUX_TOKEN", "the InfluxDB token (influxdb.token_file)").value_or("");
  return s;
}

ServeConfig ServeConfig::from_json(const nlohmann::json& j, const std::string& where) {
  const JsonObject o(j, where);
  o.only({"source", "database", "journal_dir", "http", "layout", "calibration", "geometry", "default_depth_mm",
          "commit_interval_ms", "journal_flush_interval_ms", "live_max_rate_hz", "gap_threshold_s", "reconnect",
          "queue_simulations", "sim_preset", "run_worker", "result_dir", "bed_cache_dir", "worker_threads",
          "worker_stale_after_s", "worker_upload_limit_mb", "checkpoint_every_s", "integrity_check", "soil_calibration", "mqtt", "influxdb", "executor"});
  ServeConfig c;
  c.source = o.string_or("source", "");
  c.database = o.string_or("database", c.database);
  c.journal_dir = o.string_or("journal_dir", c.journal_dir);
  if (auto h = o.optional_object("http")) {
    h->only({"address", "port", "token", "token_file", "max_connections", "max_event_streams"});
    c.http_address = h->string_or("address", c.http_address);
    c.http_port = static_cast<int>(h->integer_in("port", c.http_port, 0, 65535));
    if (h->has("token") && h->has("token_file")) throw Error(where + ": field 'http': give token or token_file, not both");
    if (h->has("token")) c.token = h->string("token");
    if (h->has("token_file")) c.token = read_secret(h->string("token_file"), nullptr, "the API token (http.token_file)");
    c.http_max_connections = static_cast<int>(h->integer_in("max_connections", 0, 0, 100000));
    c.http_max_event_streams = static_cast<int>(h->integer_in("max_event_streams", 0, 0, 100000));
  }
  c.layout = o.string_or("layout", "");
  c.calibration = o.string_or("calibration", "");
  c.geometry = o.string_or("geometry", "");
  c.default_depth_mm = o.number_or("default_depth_mm", c.default_depth_mm);
  c.commit_interval_ms = static_cast<int>(o.integer_in("commit_interval_ms", c.commit_interval_ms, 10, 1000));
  c.journal_flush_interval_ms = static_cast<int>(o.integer_in("journal_flush_interval_ms", c.journal_flush_interval_ms, 10, 1000));
  c.live_max_rate_hz = o.number_or("live_max_rate_hz", c.live_max_rate_hz);
  c.gap_threshold_s = o.number_or("gap_threshold_s", c.gap_threshold_s);
  c.queue_simulations = o.boolean_or("queue_simulations", c.queue_simulations);
  c.sim_preset = o.string_or("sim_preset", c.sim_preset);
  c.run_worker = o.boolean_or("run_worker", c.run_worker);
  c.result_dir = o.string_or("result_dir", c.result_dir);
  c.bed_cache_dir = o.string_or("bed_cache_dir", c.bed_cache_dir);
  c.worker_threads = static_cast<int>(o.integer_in("worker_threads", c.worker_threads, 0, 1024));
  c.worker_stale_after_s = static_cast<int>(o.integer_in("worker_stale_after_s", c.worker_stale_after_s, 1, 86400));
  c.worker_upload_limit_mb = static_cast<int>(o.integer_in("worker_upload_limit_mb", c.worker_upload_limit_mb, 1, 65536));
  c.checkpoint_every_s = o.number_or("checkpoint_every_s", c.checkpoint_every_s);
  c.integrity_check = o.boolean_or("integrity_check", c.integrity_check);
  if (auto sc = o.optional_object("soil_calibration")) {
    sc->only({"mode", "calibrate_at_depth_mm", "replicas", "sim_replicas", "soil_test_spheres"});
    auto& k = c.soil_calibration;
    k.mode = sc->string_or("mode", k.mode);
    if (k.mode != "auto" && k.mode != "off") sc->fail("mode", "must be \"auto\" or \"off\"");
    k.calibrate_at_depth_mm = sc->number_or("calibrate_at_depth_mm", k.calibrate_at_depth_mm);
    if (!(k.calibrate_at_depth_mm >= 0 && k.calibrate_at_depth_mm <= 2000))
      sc->fail("calibrate_at_depth_mm", "must be 0 (the middle depth with runs) ..2000");
    k.replicas = static_cast<int>(sc->integer_in("replicas", k.replicas, 1, 16));
    k.sim_replicas = static_cast<int>(sc->integer_in("sim_replicas", k.sim_replicas, 1, 16));
    k.soil_test_spheres = static_cast<int>(sc->integer_in("soil_test_spheres", k.soil_test_spheres, 0, 200000));
    if (k.soil_test_spheres > 0 && k.soil_test_spheres < 50) sc->fail("soil_test_spheres", "must be 0 (none) or at least 50");
  }
  if (auto m = o.optional_object("mqtt")) {
    m->only({"host", "port", "topic", "queue_limit", "client_id"});
    auto& q = c.mqtt;
    q.host = m->string("host");
    if (q.host.empty()) m->fail("host", "must not be empty (leave out \"mqtt\" for no broker)");
    q.port = static_cast<int>(m->integer_in("port", q.port, 1, 65535));
    q.topic = m->string_or("topic", q.topic);
    if (q.topic.empty() || q.topic.find_first_of("#+") != std::string::npos)
      m->fail("topic", "must be a topic name without the wildcards # and +");
    q.queue_limit = static_cast<int>(m->integer_in("queue_limit", q.queue_limit, 1, 1'000'000));
    q.client_id = m->string_or("client_id", q.client_id);
  }
  if (auto x = o.optional_object("influxdb")) {
    x->only({"url", "api", "org", "bucket", "db", "token_file", "queue_limit", "batch_lines"});
    auto& q = c.influxdb;
    q.url = x->string("url");
    parse_http_url(q.url, [&](const std::string& what) { x->fail("url", what); });
    q.api = x->string_or("api", q.api);
    if (q.api != "v1" && q.api != "v2") x->fail("api", "must be \"v2\" (org, bucket) or \"v1\" (db)");
    q.org = x->string_or("org", "");
    q.bucket = x->string_or("bucket", "");
    q.db = x->string_or("db", "");
    if (q.api == "v2" && (q.org.empty() || q.bucket.empty())) x->fail(q.org.empty() ? "org" : "bucket", "is needed by the v2 write API");
    if (q.api == "v1" && q.db.empty()) x->fail("db", "is needed by the v1 write API");
    q.token_file = x->string_or("token_file", "");
    q.queue_limit = static_cast<int>(x->integer_in("queue_limit", q.queue_limit, 1, 100'000'000));
    q.batch_lines = static_cast<int>(x->integer_in("batch_lines", q.batch_lines, 1, 1'000'000));
  }
  if (auto x = o.optional_object("executor")) {
    x->only({"type", "max_jobs", "sbatch_args", "furrow_path", "url", "token_file", "worker_args", "poll_interval_s"});
    auto& e = c.executor;
    e.type = x->string_or("type", e.type);
    if (e.type != "local" && e.type != "slurm") x->fail("type", "must be \"local\" or \"slurm\"");
    e.max_jobs = static_cast<int>(x->integer_in("max_jobs", e.max_jobs, 1, 100000));
    auto strings = [&](const char* key) {
      std::vector<std::string> out;
      if (!x->raw().contains(key)) return out;
      const auto& arr = x->raw().at(key);
      if (!arr.is_array()) x->fail(key, "must be an array of strings");
      for (const auto& v : arr) {
        if (!v.is_string()) x->fail(key, "must be an array of strings");
        out.push_back(v.get<std::string>());
      }
      return out;
    };
    e.sbatch_args = strings("sbatch_args");
    e.worker_args = strings("worker_args");
    e.furrow_path = x->string_or("furrow_path", e.furrow_path);
    if (e.furrow_path.empty()) x->fail("furrow_path", "must not be empty");
    e.url = x->string_or("url", "");
    if (!e.url.empty() && e.url.rfind("http://", 0) != 0) x->fail("url", "expected http://HOST:PORT");
    e.token_file = x->string_or("token_file", "");
    e.poll_interval_s = x->number_or("poll_interval_s", e.poll_interval_s);
    if (!(e.poll_interval_s >= 0.1 && e.poll_interval_s <= 3600)) x->fail("poll_interval_s", "must be 0.1..3600");
  }
  if (auto r = o.optional_object("reconnect")) {
    r->only({"initial_ms", "max_ms", "factor"});
    c.reconnect.initial = std::chrono::milliseconds(r->integer_in("initial_ms", c.reconnect.initial.count(), 1, 3'600'000));
    c.reconnect.max = std::chrono::milliseconds(r->integer_in("max_ms", c.reconnect.max.count(), 1, 3'600'000));
    c.reconnect.factor = r->number_or("factor", c.reconnect.factor);
  }
  c.validate(where);
  return c;
}

void ServeConfig::validate(const std::string& where) const {
  auto bad = [&](const char* key, const std::string& what) { throw Error(where + ": field '" + key + "': " + what); };
  if (http_port < 0 || http_port > 65535) bad("http.port", "must be 0..65535");
  if (!is_ip_address(http_address))
    bad("http.address", "'" + to_valid_utf8(http_address.substr(0, 80)) + "' is not an IP address (say 127.0.0.1, ::1 or 0.0.0.0) or localhost");
  if (http_max_event_streams > 0 && http_max_connections > 0 && http_max_event_streams >= http_max_connections)
    bad("http.max_event_streams", "must be below http.max_connections, so that the API stays reachable");
  if (!is_loopback_address(http_address) && (!token || token->size() < 16))
    bad("http.token", "binding to " + http_address +
                          " (not loopback) needs a token of at least 16 characters, checked on every request");
  if (commit_interval_ms < 10 || commit_interval_ms > 1000) bad("commit_interval_ms", "must be 10..1000");
  if (journal_flush_interval_ms < 10 || journal_flush_interval_ms > 1000) bad("journal_flush_interval_ms", "must be 10..1000");
  if (live_max_rate_hz <= 0 || live_max_rate_hz > 1000) bad("live_max_rate_hz", "must be in (0, 1000]");
  if (!(gap_threshold_s > 0 && gap_threshold_s <= 86400)) bad("gap_threshold_s", "must be in (0, 86400]");
  if (!(default_depth_mm >= 1 && default_depth_mm <= 2000)) bad("default_depth_mm", "must be 1..2000");
  if (database.empty()) bad("database", "must not be empty");
  if (journal_dir.empty()) bad("journal_dir", "must not be empty");
  if (result_dir.empty()) bad("result_dir", "must not be empty");
  if (worker_threads < 0 || worker_threads > 1024) bad("worker_threads", "must be 0 (every core) ..1024");
  if (worker_stale_after_s < 1 || worker_stale_after_s > 86400) bad("worker_stale_after_s", "must be 1..86400");
  if (!(checkpoint_every_s > 0 && checkpoint_every_s <= 86400)) bad("checkpoint_every_s", "must be in (0, 86400]");
  if (reconnect.initial.count() <= 0 || reconnect.max < reconnect.initial || !(reconnect.factor >= 1.0 && reconnect.factor <= 100))
    bad("reconnect", "needs 0 < initial_ms <= max_ms and factor >= 1");
}

ServeConfig ServeConfig::load(const std::filesystem::path& path) {
  return from_json(read_json_file(path), path.string());
}

nlohmann::json ServeConfig::to_json() const {
  nlohmann::json http = {{"address", http_address}, {"port", http_port}};
  if (token) http["token"] = "(set)";
  http["max_connections"] = http_max_connections;
  http["max_event_streams"] = http_max_event_streams;
  return {{"source", source}, {"database", database}, {"journal_dir", journal_dir}, {"http", http},
          {"layout", layout}, {"calibration", calibration}, {"geometry", geometry},
          {"default_depth_mm", default_depth_mm}, {"commit_interval_ms", commit_interval_ms},
          {"journal_flush_interval_ms", journal_flush_interval_ms}, {"live_max_rate_hz", live_max_rate_hz},
          {"gap_threshold_s", gap_threshold_s}, {"queue_simulations", queue_simulations}, {"sim_preset", sim_preset},
          {"run_worker", run_worker}, {"result_dir", result_dir}, {"bed_cache_dir", bed_cache_dir},
          {"worker_threads", worker_threads}, {"worker_stale_after_s", worker_stale_after_s}, {"worker_upload_limit_mb", worker_upload_limit_mb},
          {"checkpoint_every_s", checkpoint_every_s}, {"integrity_check", integrity_check},
          {"soil_calibration", {{"mode", soil_calibration.mode}, {"calibrate_at_depth_mm", soil_calibration.calibrate_at_depth_mm},
                                {"replicas", soil_calibration.replicas}, {"sim_replicas", soil_calibration.sim_replicas},
                                {"soil_test_spheres", soil_calibration.soil_test_spheres}}},
          {"reconnect", {{"initial_ms", reconnect.initial.count()}, {"max_ms", reconnect.max.count()},
                         {"factor", reconnect.factor}}},
          {"mqtt", mqtt.enabled() ? nlohmann::json{{"host", mqtt.host}, {"port", mqtt.port}, {"topic", mqtt.topic},
                                                   {"queue_limit", mqtt.queue_limit}, {"client_id", mqtt.client_id}}
                                  : nlohmann::json(nullptr)},
          {"executor", {{"type", executor.type}, {"max_jobs", executor.max_jobs}, {"sbatch_args", executor.sbatch_args},
                        {"furrow_path", executor.furrow_path}, {"url", executor.url}, {"token_file", executor.token_file},
                        {"worker_args", executor.worker_args}, {"poll_interval_s", executor.poll_interval_s}}},
          {"influxdb", influxdb.enabled() ? nlohmann::json{{"url", influxdb.url}, {"api", influxdb.api}, {"org", influxdb.org},
                                                           {"bucket", influxdb.bucket}, {"db", influxdb.db},
                                                           {"token_file", influxdb.token_file},
                                                           {"queue_limit", influxdb.queue_limit},
                                                           {"batch_lines", influxdb.batch_lines}}
                                          : nlohmann::json(nullptr)}};
}

}  // namespace furrow::fieldlog
