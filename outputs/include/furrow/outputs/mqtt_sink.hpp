#pragma once
// The logger's output to an MQTT broker (libmosquitto), QoS 1, JSON payloads (docs/config.md,
// "mqtt"):
//   <topic>/runs/<run id>/samples  one message per commit batch:
//     {"run_id": 3, "samples": [{"seq": 17, "t_s": 0.034, "unix_us": 1797866407157000, "draft_n": 4211.5,
//                                "vertical_n": -812.0, "force_n": [1020.1, 2110.7, 2102.2]}, ...]}
//   <topic>/runs/<run id>/events   run_started, run_stopped, gap: {"kind": ..., "run_id": ..., "unix_us": ..., ...}
//   <topic>/events                 link changes (no run)
//   <topic>/status/decode          once a second, retained: the decode counters and rates
// The calls only queue (the io thread never waits for the network); a thread of the sink's
// own hands the queue to libmosquitto while connected and makes the first connection (again
// and again, 1 s doubling to 30 s, while no broker is there); once made, libmosquitto's loop
// thread reconnects with backoff.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "furrow/outputs/output.hpp"

struct mosquitto;

namespace furrow {
class JsonObject;
}

namespace furrow::outputs {

struct MqttSinkConfig {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string topic = "furrow";
  std::size_t queue_limit = 1000;  // messages
  std::string client_id = "furrow";
  // The daemon's "mqtt" section (docs/config.md): host required; throws furrow::Error naming
  // the section and the field.
  static MqttSinkConfig from_json(const JsonObject& section);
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

  // The payloads (also what a test compares against).
  static std::string payload(const RunContext& run, const std::vector<decoder::Sample>& samples);
  static std::string payload(const RunEvent& e);
  static std::string payload(const DecodeTick& t);

 private:
  struct Message {
    std::string topic, payload;
    bool retain = false;
  };
  void send_loop();
  void try_first_connect();  // the sender thread's, until libmosquitto's loop runs
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);

  MqttSinkConfig cfg_;
  mosquitto* client_ = nullptr;
  SendQueue<Message> queue_;
  std::atomic<bool> connected_{false};
  mutable std::mutex mutex_;  // the counters and error below
  std::uint64_t published_ = 0;
  std::string last_error_;
  // The sender thread's alone (and the destructor's, after it has ended).
  bool loop_started_ = false;
  std::chrono::steady_clock::time_point next_connect_{};
  std::chrono::steady_clock::duration connect_delay_ = std::chrono::seconds(1);
  std::thread sender_;
};

}  // namespace furrow::outputs
