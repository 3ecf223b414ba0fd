#include "furrow/outputs/mqtt_sink.hpp"

#include <mosquitto.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "output_kinds.hpp"
#include "output_support.hpp"

namespace furrow::outputs {

namespace {

// libmosquitto's global set-up, once per process (it is reference counted in 2.0, but a
// function-local static keeps the pairing obvious).
struct MosquittoLibrary {
  MosquittoLibrary() { mosquitto_lib_init(); }
  ~MosquittoLibrary() { mosquitto_lib_cleanup(); }
};

void number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";  // JSON has no NaN; an unknown channel is null
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  out += buf;
}

nlohmann::json tags_json(const StaticTags& tags) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : tags) j[key] = value;
  return j;
}

// OpenSSL would ask for an encrypted client key's passphrase on the terminal: a daemon has
// none, so such a key fails at once (its error in last_error) instead of hanging.
int no_key_passphrase(char*, int, int, void*) { return 0; }

const char* or_null(const std::string& s) { return s.empty() ? nullptr : s.c_str(); }

}  // namespace

std::string MqttSink::payload(const RunContext& run, const std::vector<decoder::Sample>& samples, const std::string& tags) {
  // Written by hand: this runs for every committed sample, nlohmann's tree would triple the cost.
  // The run's name, repeat and depth, and the static tags, once per batch: what a Telegraf
  // json_v2 parser takes as the tags of every sample in it.
  std::string out = "{\"run_id\":" + std::to_string(run.id) + ",\"name\":" + dump_json(nlohmann::json(run.name)) +
                    ",\"repeat\":" + std::to_string(run.repeat) + ",\"depth_mm\":";
  number(out, run.depth_setpoint_mm);
  if (!tags.empty()) out += ",\"tags\":" + tags;
  out += ",\"samples\":[";
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    if (k) out += ',';
    out += "{\"seq\":" + std::to_string(s.seq) + ",\"t_s\":";
    number(out, s.t_s);
    // Absolute time as the HDF5 export's t_utc_us and InfluxDB's timestamp: the run's start plus t_s.
    out += ",\"unix_us\":" + std::to_string(run.started_unix_us + static_cast<std::int64_t>(std::llround(s.t_s * 1e6)));
    out += ",\"draft_n\":";
    number(out, s.draft_n);
    out += ",\"vertical_n\":";
    number(out, s.vertical_n);
    out += ",\"force_n\":[";
    for (int c = 0; c < 3; ++c) {
      if (c) out += ',';
      number(out, s.force_n[std::size_t(c)]);
    }
    out += "]}";
  }
  out += "]}";
  return out;
}

std::string MqttSink::payload(const RunEvent& e, const StaticTags& tags) {
  nlohmann::json j = e.fields;
  j["kind"] = e.kind;
  j["run_id"] = e.run_id ? nlohmann::json(*e.run_id) : nlohmann::json(nullptr);
  j["unix_us"] = e.unix_us;
  if (!tags.empty()) j["tags"] = tags_json(tags);
  return dump_json(j);
}

std::string MqttSink::payload(const DecodeTick& t, const StaticTags& tags) {
  nlohmann::json j{{"unix_us", t.unix_us},
                   {"open_run", t.open_run ? nlohmann::json(*t.open_run) : nlohmann::json(nullptr)},
                   {"link", t.link_state},
                   {"bytes_per_s", t.bytes_per_s},
                   {"frames_per_s", t.frames_per_s},
                   {"counters", t.counters.to_json()}};
  if (!tags.empty()) j["tags"] = tags_json(tags);
  return dump_json(j);
}

MqttSink::MqttSink(MqttSinkConfig cfg) : cfg_(std::move(cfg)), queue_(cfg_.queue_limit) {
  static MosquittoLibrary library;
  if (!cfg_.tags.empty()) tags_json_ = dump_json(tags_json(cfg_.tags));
  client_ = mosquitto_new(cfg_.client_id.c_str(), true, this);
  if (!client_) throw Error("mqtt: cannot create a client");
  try {
    set_up_security();
  } catch (...) {
    mosquitto_destroy(client_);
    throw;
  }
  mosquitto_connect_callback_set(client_, &MqttSink::on_connect);
  mosquitto_disconnect_callback_set(client_, &MqttSink::on_disconnect);
  mosquitto_log_callback_set(client_, &MqttSink::on_log);
  mosquitto_reconnect_delay_set(client_, 1, 30, true);
  // The first connection is made from the sender thread (try_first_connect), never here: the
  // broker may not be up yet, and the daemon must start regardless.
  sender_ = std::thread([this] { send_loop(); });
}

MqttSink::~MqttSink() {
  queue_.stop();
  if (sender_.joinable()) sender_.join();
  if (loop_started_) {
    mosquitto_disconnect(client_);
    mosquitto_loop_stop(client_, true);
  }
  mosquitto_destroy(client_);
}

void MqttSink::set_up_security() {
  if (!cfg_.username.empty()) {
    const int rc = mosquitto_username_pw_set(client_, cfg_.username.c_str(), cfg_.password ? cfg_.password->c_str() : nullptr);
    if (rc != MOSQ_ERR_SUCCESS) throw Error("mqtt: username: " + std::string(mosquitto_strerror(rc)));
  }
  if (!cfg_.tls) return;
  const auto& t = *cfg_.tls;
  int rc = mosquitto_tls_set(client_, or_null(t.ca_file), or_null(t.ca_path), or_null(t.cert_file), or_null(t.key_file),
                             no_key_passphrase);
  if (rc != MOSQ_ERR_SUCCESS)
    throw Error("mqtt: tls: " + std::string(mosquitto_strerror(rc)) + " (are ca_file, cert_file and key_file readable?)");
  // The broker's certificate checked against the CA and the host name (SSL_VERIFY_PEER: 1),
  // in the TLS versions and ciphers of the library's defaults.
  rc = mosquitto_tls_opts_set(client_, 1, nullptr, nullptr);
  if (rc != MOSQ_ERR_SUCCESS) throw Error("mqtt: tls: " + std::string(mosquitto_strerror(rc)));
}

void MqttSink::set_error(std::string e) {
  last_error_ = std::move(e);
  detail::log_change("mqtt", logged_, last_error_, "connected to " + broker());
}

std::string MqttSink::tls_failure() const {
  std::string why = "TLS with " + broker() + " failed: " + tls_error_;
  if (tls_error_.find("certificate verify failed") != std::string::npos)
    why += " (is tls.ca_file the CA that signed the broker's certificate, and is that made out to '" + cfg_.host + "'?)";
  return why;
}

void MqttSink::try_first_connect() {
  const auto now = std::chrono::steady_clock::now();
  if (loop_started_ || now < next_connect_) return;
  // A connection refused at once leaves libmosquitto's loop thread waiting for a state that
  // never comes (it reconnects only a connection it once had), so until the first connect is
  // under way, this thread tries again itself: 1 s, doubling to 30 s.
  const int rc = mosquitto_connect_async(client_, cfg_.host.c_str(), cfg_.port, 30);
  const int err = errno;
  if (rc == MOSQ_ERR_SUCCESS) {
    // From here on libmosquitto's loop thread reconnects a lost connection (with its own backoff).
    const int lrc = mosquitto_loop_start(client_);
    std::lock_guard<std::mutex> lock(mutex_);
    if (lrc == MOSQ_ERR_SUCCESS) loop_started_ = true;
    else set_error("cannot start the network thread: " + std::string(mosquitto_strerror(lrc)));
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    // On loopback the TLS handshake is made inside the connect: its failure comes here.
    if (rc == MOSQ_ERR_TLS && cfg_.tls && !tls_error_.empty()) set_error(tls_failure());
    else set_error("connect to " + broker() + ": " + (rc == MOSQ_ERR_ERRNO ? std::string(std::strerror(err)) : std::string(mosquitto_strerror(rc))));
  }
  if (!loop_started_) {
    next_connect_ = now + connect_delay_;
    connect_delay_ = std::min(connect_delay_ * 2, std::chrono::steady_clock::duration(std::chrono::seconds(30)));
  }
}

void MqttSink::on_connect(mosquitto*, void* self, int rc) {
  auto* s = static_cast<MqttSink*>(self);
  {
    std::lock_guard<std::mutex> lock(s->mutex_);
    s->connected_ = rc == 0;
    s->refused_ = rc != 0;
    if (rc == 0) {
      // What went wrong before is past once the broker has taken us: /api/status says now.
      s->tls_error_.clear();
      s->set_error("");
    } else {
      // The CONNACK's reason (MQTT 3.1.1: 4 bad user name or password, 5 not authorised).
      std::string reason = mosquitto_connack_string(rc);
      if (reason.rfind("Connection Refused: ", 0) == 0) reason.erase(0, 20);
      if (!reason.empty() && reason.back() == '.') reason.pop_back();
      std::string why = "the broker at " + s->broker() + " refused the connection: " + reason;
      if (rc == 4 || rc == 5)
        why += s->cfg_.username.empty() ? " (no username given: set username and password_file, if the broker allows no anonymous client)"
                                        : " (check the username '" + s->cfg_.username + "' and its password)";
      s->set_error(why);
    }
  }
  s->queue_.notify();
}

void MqttSink::on_disconnect(mosquitto*, void* self, int rc) {
  auto* s = static_cast<MqttSink*>(self);
  std::lock_guard<std::mutex> lock(s->mutex_);
  s->connected_ = false;
  // A refusal's reason stays: its disconnect follows at once and would hide it (a later
  // disconnect, as the broker going away, says its own).
  if (s->refused_) {
    s->refused_ = false;
    return;
  }
  if (rc == 0) return;
  if (s->cfg_.tls && !s->tls_error_.empty()) return s->set_error(s->tls_failure());
  s->set_error("disconnected from " + s->broker() + ": " + std::string(mosquitto_strerror(rc)));
}

void MqttSink::on_log(mosquitto*, void* self, int level, const char* text) {
  if (level != MOSQ_LOG_ERR || !text) return;
  // libmosquitto's errors, OpenSSL's among them ("OpenSSL Error[0]: error:0A000086:SSL
  // routines::certificate verify failed"): the first of each burst is the reason. A failed
  // handshake may end with no callback at all (no connection was ever made), so while not
  // connected it is last_error at once.
  std::string_view t(text);
  if (t.rfind("OpenSSL Error[", 0) == 0) {
    if (t.rfind("OpenSSL Error[0]", 0) != 0) return;
    if (const auto colon = t.rfind(':'); colon != std::string_view::npos) t.remove_prefix(colon + 1);
  }
  auto* s = static_cast<MqttSink*>(self);
  std::lock_guard<std::mutex> lock(s->mutex_);
  s->tls_error_ = std::string(t);
  if (s->cfg_.tls && !s->connected_) s->set_error(s->tls_failure());
}

void MqttSink::samples(const RunContext& run, const std::vector<decoder::Sample>& samples) {
  if (samples.empty()) return;
  queue_.push({cfg_.topic + "/runs/" + std::to_string(run.id) + "/samples", payload(run, samples, tags_json_)});
}

void MqttSink::event(const RunEvent& e) {
  queue_.push({e.run_id ? cfg_.topic + "/runs/" + std::to_string(*e.run_id) + "/events" : cfg_.topic + "/events",
               payload(e, cfg_.tags)});
}

void MqttSink::decode_tick(const DecodeTick& t) {
  // Retained: a dashboard that subscribes later sees the last counters at once.
  queue_.push({cfg_.topic + "/status/decode", payload(t, cfg_.tags), true});
}

void MqttSink::send_loop() {
  while (!queue_.stopping()) {
    try_first_connect();
    auto batch = queue_.take(64, std::chrono::milliseconds(500), [this] { return connected_.load(); });
    for (std::size_t k = 0; k < batch.size(); ++k) {
      const auto& m = batch[k];
      const int rc = mosquitto_publish(client_, nullptr, m.topic.c_str(), int(m.payload.size()), m.payload.data(), 1, m.retain);
      std::lock_guard<std::mutex> lock(mutex_);
      if (rc == MOSQ_ERR_SUCCESS) {
        ++published_;
        continue;
      }
      // Not connected after all: the rest goes back to the front, to go when it is.
      set_error("publish: " + std::string(mosquitto_strerror(rc)));
      if (rc == MOSQ_ERR_NO_CONN || rc == MOSQ_ERR_CONN_LOST) connected_ = false;
      queue_.put_back({std::make_move_iterator(batch.begin() + std::ptrdiff_t(k)), std::make_move_iterator(batch.end())});
      break;
    }
  }
}

nlohmann::json MqttSink::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {{"host", cfg_.host},
          {"port", cfg_.port},
          {"topic", cfg_.topic},
          {"tls", cfg_.tls.has_value()},
          {"username", cfg_.username.empty() ? nlohmann::json(nullptr) : nlohmann::json(cfg_.username)},
          {"connected", connected_.load()},
          {"queued", queue_.size()},
          {"published", published_},
          {"dropped", queue_.dropped()},
          {"last_error", last_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_error_)}};
}

namespace {

MqttTls read_tls(const JsonObject& t) {
  t.only({"ca_file", "ca_path", "cert_file", "key_file"});
  MqttTls x;
  x.ca_file = t.string_or("ca_file", "");
  x.ca_path = t.string_or("ca_path", "");
  x.cert_file = t.string_or("cert_file", "");
  x.key_file = t.string_or("key_file", "");
  if (x.ca_file.empty() && x.ca_path.empty())
    t.fail("ca_file", "is needed to check the broker's certificate (or ca_path, a folder of CA certificates such as /etc/ssl/certs)");
  if (x.cert_file.empty() != x.key_file.empty())
    t.fail(x.cert_file.empty() ? "cert_file" : "key_file", "a client certificate needs both cert_file and key_file");
  return x;
}

// The files TLS will read, read now, so that a wrong path is named by its field at start.
void check_tls_files(const JsonObject& t, const MqttTls& x) {
  const std::pair<const char*, const std::string*> files[] = {
      {"ca_file", &x.ca_file}, {"cert_file", &x.cert_file}, {"key_file", &x.key_file}};
  for (const auto& [key, path] : files) {
    if (path->empty()) continue;
    std::ifstream in(*path);
    if (!in) t.fail(key, *path + ": cannot be read");
  }
  std::error_code ec;
  if (!x.ca_path.empty() && !std::filesystem::is_directory(x.ca_path, ec)) t.fail("ca_path", x.ca_path + ": not a folder");
}

}  // namespace

MqttSinkConfig MqttSinkConfig::from_json(const JsonObject& m) {
  detail::refuse_inline_secret(m, "password", "name a file with password_file, or use $CREDENTIALS_DIRECTORY/mqtt-password or $FURROW_MQTT_PASSWORD");
  m.only({"host", "port", "topic", "queue_limit", "client_id", "username", "password_file", "tls", "tags"});
  MqttSinkConfig q;
  q.host = m.string("host");
  if (q.host.empty()) m.fail("host", "must not be empty (leave out \"mqtt\" for no broker)");
  if (const auto t = m.optional_object("tls")) q.tls = read_tls(*t);
  q.port = static_cast<int>(m.integer_in("port", q.tls ? 8883 : q.port, 1, 65535));
  q.topic = m.string_or("topic", q.topic);
  if (q.topic.empty() || q.topic.find_first_of("#+") != std::string::npos)
    m.fail("topic", "must be a topic name without the wildcards # and +");
  q.queue_limit = std::size_t(m.integer_in("queue_limit", static_cast<long long>(q.queue_limit), 1, 1'000'000));
  q.client_id = m.string_or("client_id", q.client_id);
  q.username = m.string_or("username", "");
  if (m.has("username") && q.username.empty()) m.fail("username", "must not be empty (leave it out for none)");
  q.password_file = m.string_or("password_file", "");
  if (m.has("password_file") && q.password_file.empty()) m.fail("password_file", "must not be empty (leave it out for none)");
  if (!q.password_file.empty() && q.username.empty()) m.fail("password_file", "needs a username");
  q.tags = detail::read_static_tags(m);
  return q;
}

void MqttSinkConfig::read_password() {
  if (username.empty()) return;  // MQTT sends no password without a user name
  password = detail::read_output_secret(password_file, "mqtt-password", "FURROW_MQTT_PASSWORD",
                                        "the MQTT password (mqtt.password_file)");
}

namespace detail {
void check_mqtt_output(const JsonObject& section) { (void)MqttSinkConfig::from_json(section); }
std::unique_ptr<Output> make_mqtt_output(const JsonObject& section) {
  auto cfg = MqttSinkConfig::from_json(section);
  if (cfg.tls) check_tls_files(section.object("tls"), *cfg.tls);
  cfg.read_password();
  return std::make_unique<MqttSink>(std::move(cfg));
}
}  // namespace detail

}  // namespace furrow::outputs
