#include "furrow/outputs/mqtt_sink.hpp"

#include <mosquitto.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "furrow/common/error.hpp"
#include "furrow/common/json_file.hpp"
#include "output_kinds.hpp"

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

}  // namespace

std::string MqttSink::payload(const RunContext& run, const std::vector<decoder::Sample>& samples) {
  // Written by hand: this runs for every committed sample, nlohmann's tree would triple the cost.
  std::string out = "{\"run_id\":" + std::to_string(run.id) + ",\"samples\":[";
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

std::string MqttSink::payload(const RunEvent& e) {
  nlohmann::json j = e.fields;
  j["kind"] = e.kind;
  j["run_id"] = e.run_id ? nlohmann::json(*e.run_id) : nlohmann::json(nullptr);
  j["unix_us"] = e.unix_us;
  return j.dump();
}

std::string MqttSink::payload(const DecodeTick& t) {
  return nlohmann::json{{"unix_us", t.unix_us},
                        {"open_run", t.open_run ? nlohmann::json(*t.open_run) : nlohmann::json(nullptr)},
                        {"link", t.link_state},
                        {"bytes_per_s", t.bytes_per_s},
                        {"frames_per_s", t.frames_per_s},
                        {"counters", t.counters.to_json()}}
      .dump();
}

MqttSink::MqttSink(MqttSinkConfig cfg) : cfg_(std::move(cfg)), queue_(cfg_.queue_limit) {
  static MosquittoLibrary library;
  client_ = mosquitto_new(cfg_.client_id.c_str(), true, this);
  if (!client_) throw Error("mqtt: cannot create a client");
  mosquitto_connect_callback_set(client_, &MqttSink::on_connect);
  mosquitto_disconnect_callback_set(client_, &MqttSink::on_disconnect);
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
    else last_error_ = "cannot start the network thread: " + std::string(mosquitto_strerror(lrc));
  } else {
    std::lock_guard<std::mutex> lock(mutex_);
    last_error_ = "connect to " + cfg_.host + ":" + std::to_string(cfg_.port) + ": " +
                  (rc == MOSQ_ERR_ERRNO ? std::string(std::strerror(err)) : std::string(mosquitto_strerror(rc)));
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
    // What went wrong before is past once the broker has taken us: /api/status says now.
    if (rc == 0) s->last_error_.clear();
    else s->last_error_ = mosquitto_connack_string(rc);
  }
  s->queue_.notify();
}

void MqttSink::on_disconnect(mosquitto*, void* self, int rc) {
  auto* s = static_cast<MqttSink*>(self);
  std::lock_guard<std::mutex> lock(s->mutex_);
  s->connected_ = false;
  if (rc != 0) s->last_error_ = "disconnected: " + std::string(mosquitto_strerror(rc));
}

void MqttSink::samples(const RunContext& run, const std::vector<decoder::Sample>& samples) {
  if (samples.empty()) return;
  queue_.push({cfg_.topic + "/runs/" + std::to_string(run.id) + "/samples", payload(run, samples)});
}

void MqttSink::event(const RunEvent& e) {
  queue_.push({e.run_id ? cfg_.topic + "/runs/" + std::to_string(*e.run_id) + "/events" : cfg_.topic + "/events", payload(e)});
}

void MqttSink::decode_tick(const DecodeTick& t) {
  // Retained: a dashboard that subscribes later sees the last counters at once.
  queue_.push({cfg_.topic + "/status/decode", payload(t), true});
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
      last_error_ = mosquitto_strerror(rc);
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
          {"connected", connected_.load()},
          {"queued", queue_.size()},
          {"published", published_},
          {"dropped", queue_.dropped()},
          {"last_error", last_error_.empty() ? nlohmann::json(nullptr) : nlohmann::json(last_error_)}};
}

MqttSinkConfig MqttSinkConfig::from_json(const JsonObject& m) {
  m.only({"host", "port", "topic", "queue_limit", "client_id"});
  MqttSinkConfig q;
  q.host = m.string("host");
  if (q.host.empty()) m.fail("host", "must not be empty (leave out \"mqtt\" for no broker)");
  q.port = static_cast<int>(m.integer_in("port", q.port, 1, 65535));
  q.topic = m.string_or("topic", q.topic);
  if (q.topic.empty() || q.topic.find_first_of("#+") != std::string::npos)
    m.fail("topic", "must be a topic name without the wildcards # and +");
  q.queue_limit = std::size_t(m.integer_in("queue_limit", static_cast<long long>(q.queue_limit), 1, 1'000'000));
  q.client_id = m.string_or("client_id", q.client_id);
  return q;
}

namespace detail {
void check_mqtt_output(const JsonObject& section) { (void)MqttSinkConfig::from_json(section); }
std::unique_ptr<Output> make_mqtt_output(const JsonObject& section) {
  return std::make_unique<MqttSink>(MqttSinkConfig::from_json(section));
}
}  // namespace detail

}  // namespace furrow::outputs
