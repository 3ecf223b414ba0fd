#pragma once
// Helpers for the source tests: run an io_context until a condition holds (bounded), collect
// what a source delivers, make test bytes.
#include <chrono>
#include <cstdint>
#include <functional>
#include <ostream>
#include <random>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "furrow/daq/source.hpp"

namespace furrow::daq {
// gtest prints states by name.
inline void PrintTo(LinkState s, std::ostream* os) { *os << link_state_name(s); }
}  // namespace furrow::daq

namespace furrow::testing {

using namespace std::chrono_literals;

// Runs `io` in slices until pred() is true or `timeout` passes; returns pred().
inline bool run_until(boost::asio::io_context& io, const std::function<bool()>& pred,
                      std::chrono::milliseconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= deadline) return pred();
    io.restart();
    if (io.run_for(10ms) == 0) std::this_thread::sleep_for(1ms);
  }
  return true;
}

// Runs `io` for a while (to see that nothing more happens).
inline void run_for(boost::asio::io_context& io, std::chrono::milliseconds d) {
  const auto deadline = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < deadline) {
    io.restart();
    if (io.run_for(5ms) == 0) std::this_thread::sleep_for(1ms);
  }
}

inline std::vector<std::uint8_t> random_bytes(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

// Everything a source delivered, and every status it reported.
struct Collected {
  std::vector<std::uint8_t> bytes;
  std::vector<daq::Clock::time_point> arrivals;
  std::vector<std::size_t> chunk_sizes;
  std::vector<daq::SourceStatus> statuses;

  daq::Source::ChunkHandler chunk_handler() {
    return [this](std::span<const std::uint8_t> b, daq::Clock::time_point t) {
      bytes.insert(bytes.end(), b.begin(), b.end());
      arrivals.push_back(t);
      chunk_sizes.push_back(b.size());
    };
  }
  daq::Source::StatusHandler status_handler() {
    return [this](const daq::SourceStatus& s) { statuses.push_back(s); };
  }
  void start(daq::Source& s) { s.start(chunk_handler(), status_handler()); }
};

inline daq::ReconnectPolicy fast_policy() {
  daq::ReconnectPolicy p;
  p.initial = 20ms;
  p.max = 100ms;
  p.factor = 2.0;
  p.connect_timeout = 2000ms;
  return p;
}

}  // namespace furrow::testing
