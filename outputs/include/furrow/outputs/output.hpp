#pragma once
// What the field logger hands the tools a lab already runs (an MQTT broker, InfluxDB): every
// committed sample, the run events, and the decode counters once a second. An output is a sink
// in the pipeline (Telegraf's outputs): its calls come on the logger's io thread and must only
// queue; sending is the output's own thread's job, so a slow or absent server never holds up
// logging. What a full queue cannot hold is dropped, oldest first, and counted: the database
// keeps every sample either way.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "furrow/decoder/frame_decoder.hpp"
#include "furrow/decoder/sample.hpp"

namespace furrow::outputs {

// The run that samples belong to: a sample's absolute time is started_unix_us + t_s.
struct RunContext {
  std::int64_t id = 0;
  std::int64_t started_unix_us = 0;
  double depth_setpoint_mm = 0;
  double speed_setpoint_mps = 0;
  int repeat = 1;
  std::string name;  // the run's name as stored ("220 mm #1" when none was given)
};

// An output's static tags, from its section's "tags" object (docs/config.md, "Static tags"):
// key and value, in key order, checked as the config is read (non-empty, no control
// characters or backslashes, no key that furrow writes itself).
using StaticTags = std::vector<std::pair<std::string, std::string>>;

// Something that happened to a run or the link: kind "run_started", "run_stopped", "gap"
// (a link outage inside a run) or "link" (the source's state changed). Fields by kind in
// docs/config.md ("Outputs").
struct RunEvent {
  std::string kind;
  std::optional<std::int64_t> run_id;
  std::int64_t unix_us = 0;
  nlohmann::json fields = nlohmann::json::object();
};

// The stream decoder's counters over the daemon's life, with the last second's rates.
struct DecodeTick {
  std::int64_t unix_us = 0;
  std::optional<std::int64_t> open_run;
  std::string link_state;
  double bytes_per_s = 0, frames_per_s = 0;
  decoder::DecodeCounters counters;
};

class Output {
 public:
  virtual ~Output() = default;
  virtual void samples(const RunContext& run, const std::vector<decoder::Sample>& samples) = 0;
  virtual void event(const RunEvent& e) = 0;
  virtual void decode_tick(const DecodeTick& t) = 0;
  virtual nlohmann::json status() const = 0;  // one entry of /api/status "outputs"
};

// The bounded queue between the io thread and an output's sender: push never waits; when it
// is full the oldest entry goes and is counted.
template <class T>
class SendQueue {
 public:
  explicit SendQueue(std::size_t limit) : limit_(limit) {}

  void push(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(item));
      while (queue_.size() > limit_) {
        queue_.pop_front();
        ++dropped_;
      }
    }
    wake_.notify_all();
  }
  // Takes up to max_items once `ready()` holds and the queue has any (or stop/timeout): empty
  // when nothing was taken. ready() is checked under the queue's lock.
  template <class Ready>
  std::vector<T> take(std::size_t max_items, std::chrono::milliseconds timeout, Ready ready) {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait_for(lock, timeout, [&] { return stopping_ || (ready() && !queue_.empty()); });
    std::vector<T> out;
    if (stopping_ || !ready()) return out;
    while (!queue_.empty() && out.size() < max_items) {
      out.push_back(std::move(queue_.front()));
      queue_.pop_front();
    }
    return out;
  }
  // What could not be sent goes back to the front, in its order, to go first next time (the
  // limit still holds: if new entries came meanwhile, the oldest are dropped).
  void put_back(std::vector<T> items) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = items.rbegin(); it != items.rend(); ++it) queue_.push_front(std::move(*it));
    while (queue_.size() > limit_) {
      queue_.pop_front();
      ++dropped_;
    }
  }
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
  }
  void notify() { wake_.notify_all(); }
  bool stopping() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stopping_;
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return queue_.size();
  }
  std::uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  std::size_t limit_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<T> queue_;
  std::uint64_t dropped_ = 0;
  bool stopping_ = false;
};

}  // namespace furrow::outputs
