#pragma once
// The logger's output to an MQTT broker (libmosquitto), QoS 1, JSON payloads (docs/config.md,
// "mqtt"):
//   <topic>/runs/<run id>/samples  one message per commit batch:
//     {"run_id": 3, "name": "220 mm #1", "repeat": 1, "depth_mm": 220, "tags": {"site": ...},
//      "samples": [{"seq": 17, "t_s": 0.034, "unix_us": 1797866407157000, "draft_n": 4211.5,
//                   "vertical_n": -812.0, "force_n": [1020.1, 2110.7, 2102.2]}, ...]}
//   <topic>/runs/<run id>/events   run_started, run_stopped, gap: {"kind": ..., "run_id": ..., "unix_us": ..., ...}
//   <topic>/events                 link changes (no run)
//   <topic>/status/decode          once a second, retained: the decode counters and rates
// ("tags", the section's static tags, only when it has some.) Optionally a username and a
// password (from a file, systemd's credential or the environment) and TLS with a CA file and
// a client certificate; a refusal or a failed handshake is named in last_error and on stderr.
// The calls only queue (the io thread never waits for the network); a thread of the sink's
// own hands the queue to libmosquitto while connected and makes the first connection (again
// and again, 1 s doubling to 30 s, while no broker is there); once made, libmosquitto's loop
// thread reconnects with backoff.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "furrow/outputs/output.hpp"

struct mosquitto;

namespace furrow {
class JsonObject;
}

namespace furrow::outputs {

struct MqttTls {
  std::string ca_file, ca_path;     // the CA that signed the broker's certificate (one of them)
  std::string cert_file, key_file;  // a client certificate and its key (both or neither)
};

struct MqttSinkConfig {
  std::string host = "127.0.0.1";
  int port = 1883;  // 8883 with tls
  std::string topic = "furrow";
  std::size_t queue_limit = 1000;  // messages
  std::string client_id = "furrow";
  std::string username;       // empty: none (anonymous)
  std::string password_file;  // where read_password() reads it
  std::optional<std::string> password;  // never in the config itself
  std::optional<MqttTls> tls;
  StaticTags tags;
  // The daemon's "mqtt" section (docs/config.md): host required; throws furrow::Error naming
  // the section and the field. Reads no file.
  static MqttSinkConfig from_json(const JsonObject& section);
  // With a username: the password from password_file, else $CREDENTIALS_DIRECTORY/mqtt-password,
  // else $FURROW_MQTT_PASSWORD (none: the username alone). Throws naming the file.
  void read_password();
};

class MqttSink final : public Output {
 public:
  explicit MqttSink(MqttSinkConfig cfg);
  ~MqttSink() override;
  MqttSink(const MqttSink&) = delete;
  MqttSink& operator=(const MqttSink&) = delete;

  void samples(const RunContext& run, const std::vector<decoder::Sample>& samples) override;
  void event(const RunEvent& e) override;
  void decode_tick(const DecodeTick& t) override;
  nlohmann::json status() const override;

  // The payloads (also what a test compares against); `tags` is the static tags' JSON
  // object, or empty for none.
  static std::string payload(const RunContext& run, const std::vector<decoder::Sample>& samples,
                             const std::string& tags = "");
  static std::string payload(const RunEvent& e, const StaticTags& tags = {});
  static std::string payload(const DecodeTick& t, const StaticTags& tags = {});

 private:
  struct Message {
    std::string topic, payload;
    bool retain = false;
  };
  void send_loop();
  void try_first_connect();  // the sender thread's, until libmosquitto's loop runs
  void set_up_security();    // the constructor's: username, password, TLS
  void set_error(std::string e);  // with mutex_ held: last_error_, and stderr when it changed
  std::string tls_failure() const;  // with mutex_ held: last_error_ for a failed handshake
  std::string broker() const { return cfg_.host + ":" + std::to_string(cfg_.port); }
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_log(mosquitto*, void* self, int level, const char* text);

  MqttSinkConfig cfg_;
  mosquitto* client_ = nullptr;
  SendQueue<Message> queue_;
  std::atomic<bool> connected_{false};
  mutable std::mutex mutex_;  // the counters and error below
  std::uint64_t published_ = 0;
  std::string last_error_;
  std::string tls_error_;   // libmosquitto's last OpenSSL error line, for the next disconnect
  bool refused_ = false;    // the broker's CONNACK refused us: its reason stays last_error_
  std::string logged_;       // what stderr was last told (detail::log_change)
  std::string tags_json_;   // the static tags as a JSON object's text ("" for none)
  // The sender thread's alone (and the destructor's, after it has ended).
  bool loop_started_ = false;
  std::chrono::steady_clock::time_point next_connect_{};
  std::chrono::steady_clock::duration connect_delay_ = std::chrono::seconds(1);
  std::thread sender_;
};

}  // namespace furrow::outputs
