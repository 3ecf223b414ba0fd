#pragma once
// What the queue's integration tests share: waiting for a condition, reading a job back from
// the database, and queueing a pass job directly.
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "furrow/jobs/job_queue.hpp"
#include "furrow/store/run_store.hpp"

namespace furrow::testing {

template <class Pred>
bool wait_for(Pred&& pred, std::chrono::milliseconds limit, std::chrono::milliseconds every = std::chrono::milliseconds(100)) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(every);
  }
  return pred();
}

inline jobs::Job job_in(const std::string& db, std::int64_t id) {
  sql::Database d(db);
  auto j = jobs::JobQueue(d).get(id);
  if (!j) throw std::runtime_error("no job " + std::to_string(id));
  return *j;
}

// A pass job of the `test` preset; returns its id.
inline std::int64_t enqueue_pass(const std::string& db, double depth, double speed,
                                 const nlohmann::json& overrides = nlohmann::json::object()) {
  store::RunStore st(db);
  jobs::SimParams p;
  p.depth_setpoint_mm = depth;
  p.speed_setpoint_mps = speed;
  p.preset = "test";
  p.overrides = overrides;
  return jobs::JobQueue(st.db()).enqueue(p).first;
}

}  // namespace furrow::testing
