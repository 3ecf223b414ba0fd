#include "furrow/fieldlog/live_feed.hpp"

#include <cstdio>
#include <iterator>

namespace furrow::fieldlog {

std::string LiveSample::to_json() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"run_id\":%s,\"seq\":%llu,\"t_s\":%.4f,\"force_n\":[%.2f,%.2f,%.2f],\"draft_n\":%.2f,"
                "\"vertical_n\":%.2f,\"arrival_unix_us\":%lld}",
                run_id ? std::to_string(*run_id).c_str() : "null", static_cast<unsigned long long>(sample.seq),
                sample.t_s, sample.force_n[0], sample.force_n[1], sample.force_n[2], sample.draft_n, sample.vertical_n,
                static_cast<long long>(arrival_unix_us));
  return buf;
}

int LiveFeed::subscribe(Handler h) {
  const int id = next_id_++;
  subscribers_[id] = std::move(h);
  return id;
}

void LiveFeed::unsubscribe(int id) { subscribers_.erase(id); }

void LiveFeed::publish(const decoder::Sample& s, std::optional<std::int64_t> run_id, std::int64_t arrival_unix_us) {
  if (run_id != last_run_) {
    last_run_ = run_id;
    last_t_ = -1e300;
  }
  // Decimate by sample time to at most max_rate_hz events per second.
  if (s.t_s - last_t_ < 1.0 / max_rate_hz_ - 1e-6) return;
  last_t_ = s.t_s;
  if (subscribers_.empty()) return;
  const LiveSample ls{run_id, s, arrival_unix_us};
  for (auto it = subscribers_.begin(); it != subscribers_.end();) {
    auto next = std::next(it);  // a handler may unsubscribe itself
    it->second(ls);
    it = next;
  }
}

}  // namespace furrow::fieldlog
