#pragma once
// The field logger's live view: every decoded sample, decimated by its time, to the
// subscribers (/api/live), during a run and between runs.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "furrow/decoder/sample.hpp"

namespace furrow::fieldlog {

struct LiveSample {
  std::optional<std::int64_t> run_id;
  decoder::Sample sample;
  std::int64_t arrival_unix_us = 0;  // when the chunk that completed it arrived
  std::string to_json() const;
};

class LiveFeed {
 public:
  using Handler = std::function<void(const LiveSample&)>;
  explicit LiveFeed(double max_rate_hz) : max_rate_hz_(max_rate_hz) {}

  int subscribe(Handler h);
  void unsubscribe(int id);  // a handler may unsubscribe itself
  // At most max_rate_hz samples a second by sample time (counted afresh when the run changes)
  // go to every subscriber.
  void publish(const decoder::Sample& s, std::optional<std::int64_t> run_id, std::int64_t arrival_unix_us);

 private:
  double max_rate_hz_;
  std::map<int, Handler> subscribers_;
  int next_id_ = 1;
  double last_t_ = -1e300;
  std::optional<std::int64_t> last_run_;
};

}  // namespace furrow::fieldlog
