#pragma once
// Committed samples to an MQTT broker (libmosquitto). One message per commit batch on
// <topic>/runs/<run id>/samples, QoS 1, payload JSON (docs/config.md, "mqtt"):
//   {"run_id": 3, "samples": [{"seq": 17, "t_s": 0.034, "draft_n": 4211.5, "vertical_n": -812.0,
//                              "force_n": [1020.1, 2110.7, 2102.2]}, ...]}
// push() only queues (the io thread never waits for the network); a thread of the sink's own
// hands the queue to libmosquitto while connected, and libmosquitto's loop thread reconnects.
// The queue is bounded: when it is full the oldest batch is dropped and counted.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/sample.hpp"

struct mosquitto;

namespace furrow::outputs {

struct MqttSinkConfig {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string topic = "furrow";
  std::size_t queue_limit = 1000;  // batches
  std::string client_id = "furrow";
};

class MqttSink {
 public:
  explicit MqttSink(MqttSinkConfig cfg);
  ~MqttSink();
  MqttSink(const MqttSink&) = delete;
  MqttSink& operator=(const MqttSink&) = delete;

  void push(std::int64_t run_id, const std::vector<decoder::Sample>& samples);
  nlohmann::json status() const;
  // The payload of one batch (also what a test compares against).
  static std::string payload(std::int64_t run_id, const std::vector<decoder::Sample>& samples);

 private:
  struct Message {
    std::string topic, payload;
  };
  void send_loop();
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);

  MqttSinkConfig cfg_;
  mosquitto* client_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Message> queue_;
  std::atomic<bool> connected_{false}, stopping_{false};
  std::uint64_t published_ = 0, dropped_ = 0;
  std::string last_error_;
  std::thread sender_;
};

}  // namespace furrow::outputs
