#pragma once
// A byte source: the collector's stream arriving over serial, TCP, UDP, or replayed from a
// file. Every source runs on the caller's io_context, delivers chunks of bytes with their
// arrival time, reconnects by itself with backoff when the link drops, and says so in its
// status. A new source is one file and one line in the registry (source_registry.cpp).
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>

#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>

namespace furrow::daq {

using Clock = std::chrono::system_clock;

enum class LinkState { connecting, up, down, finished };
const char* link_state_name(LinkState s);

struct SourceStatus {
  std::string uri;
  LinkState state = LinkState::connecting;
  std::string last_error;        // names the device or address, e.g. "/dev/ttyUSB0: No such file or directory"
  Clock::time_point last_error_at{};  // when last_error happened (epoch while there is none); it stays after the link is up again
  std::uint64_t bytes = 0;
  std::uint64_t chunks = 0;
  std::uint64_t reconnects = 0;  // successful connections after the first
  Clock::time_point state_since{};
  // Connection attempts made (opens, connects, binds; the first included) and
  // the link's endpoints: `local` is the bound address of tcp-listen and udp (the real port
  // when the URI asked for port 0) or the local end of a tcp connection; `peer` is the
  // connected peer of tcp and tcp-listen. Both empty when there is none.
  std::uint64_t attempts = 0;
  std::string local, peer;
  nlohmann::json to_json() const;
};

// A parsed source URI: scheme://rest?k=v&k=v
struct SourceUri {
  std::string text, scheme, target;  // target: path or host:port
  std::map<std::string, std::string> query;
  static SourceUri parse(const std::string& uri);  // throws furrow::Error naming the URI
};

struct ReconnectPolicy {
  std::chrono::milliseconds initial{200};
  std::chrono::milliseconds max{5000};
  double factor = 2.0;
  // A TCP connect (resolve included) that takes longer than this is abandoned
  // and counted as a failed attempt.
  std::chrono::milliseconds connect_timeout{10000};
};

class Source {
 public:
  using ChunkHandler = std::function<void(std::span<const std::uint8_t> bytes, Clock::time_point arrival)>;
  using StatusHandler = std::function<void(const SourceStatus&)>;

  virtual ~Source() = default;
  // Begins reading; handlers are called on the io_context's thread (never from inside
  // start()). on_status is called on every state change and after every failed attempt;
  // bytes/chunks in status() are updated with each chunk without a status call. Handlers
  // should not throw: an exception propagates out of io_context::run() (the source keeps
  // its reads going). Call start() once.
  virtual void start(ChunkHandler on_chunk, StatusHandler on_status) = 0;
  // Stops reading and cancels reconnects; no handler is called after stop() returns. May be
  // called from a handler or from another thread (it then waits for a running handler to
  // return, and the sockets are closed on the io thread). The destructor calls stop().
  // Destroy sources before their io_context.
  virtual void stop() = 0;
  // Read it on the io thread (in a handler, or a function posted to the io_context), or
  // while the io_context is not running: the io thread updates it.
  virtual const SourceStatus& status() const = 0;
};

// serial:///dev/ttyUSB0?baud=115200, tcp://host:port, tcp-listen://127.0.0.1:port,
// udp://127.0.0.1:port, file://PATH?rate=realtime|max. Throws furrow::Error for an unknown
// scheme or a bad parameter, naming it.
// In detail:
//   serial:///abs/path or serial:/abs/path, baud=9600|19200|38400|57600|115200 (default
//     115200); 8N1, no flow control, raw; an exclusive flock keeps a second reader off.
//   tcp://host:port (also [v6]:port): connect, keepalive, reconnect with backoff.
//   tcp-listen://[addr:]port and udp://[addr:]port: addr defaults to 127.0.0.1; port 0 binds
//     any free port (status().local says which). tcp-listen takes one peer at a time (the next
//     waits in the backlog until the current one drops).
//   file://PATH (file:///abs, file://rel/path, file:/abs): rate=realtime|max (default
//     realtime), bytes_per_s=N (plain recordings at realtime, default 2300), max_gap_ms=N
//     (journals at realtime: cap long silences), clock=now|original (journals: deliver the
//     recorded arrival times). State `finished` at the end of the file.
// Unknown parameters are errors. Percent-escapes (%20) are decoded in the path and values.
std::unique_ptr<Source> make_source(boost::asio::io_context& io, const std::string& uri,
                                    ReconnectPolicy policy = {});

}  // namespace furrow::daq
