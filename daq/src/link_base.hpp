#pragma once
// What every source shares: the status, the user's handlers, the stop flag, the backoff
// timer. A source's state lives in a `Link` owned by a shared_ptr; every asynchronous
// handler holds that pointer and checks the stop flag under the link's mutex first, so a
// handler may run after its Source was destroyed (cancelled operations complete later) but
// it never touches the caller's handlers once stop() has returned.
#include <array>
#include <concepts>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <boost/asio/buffer.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/system/error_code.hpp>

#include "furrow/daq/source.hpp"

namespace furrow::daq::detail {

class Link : public std::enable_shared_from_this<Link> {
 public:
  Link(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy);
  virtual ~Link() = default;
  Link(const Link&) = delete;
  Link& operator=(const Link&) = delete;

  void start(Source::ChunkHandler on_chunk, Source::StatusHandler on_status);
  void stop();
  const SourceStatus& status() const { return status_; }

 protected:
  // Called once on the io thread after start(), under the lock.
  virtual void begin() = 0;
  // Called on the io thread after stop(): cancel and close everything. Must not throw.
  virtual void close_all() noexcept = 0;

  // Wraps a handler body: keeps the link alive, takes the lock, drops the call if stopped,
  // and rethrows afterwards what a user handler threw (the body itself always completes, so
  // the next read is always started).
  template <class F>
  auto guarded(F f) {
    // Constrained, so Asio's overload resolution (e.g. async_connect) can see the signature.
    return [self = shared_from_this(), f = std::move(f)]<class... A>(A&&... args) mutable -> void
      requires std::invocable<F&, A...>
    {
      std::exception_ptr ep;
      {
        std::lock_guard lk(self->m_);
        if (self->stopped_) return;
        f(std::forward<A>(args)...);
        ep = std::exchange(self->user_exception_, nullptr);
      }
      if (ep) std::rethrow_exception(ep);
    };
  }

  // Status changes; each calls on_status (also when only the error text changed).
  void set_state(LinkState s, std::string error = {});
  // A link came up: state up, reconnects counted after the first. (The backoff delay goes
  // back to policy.initial when data arrives.)
  void link_up();
  // A connection attempt failed or a link dropped: state `down` (or `s`), then `retry` runs
  // after the backoff delay.
  void fail_and_retry(const std::string& error, std::function<void()> retry, LinkState s = LinkState::down);
  void count_attempt() { ++status_.attempts; }
  void notify();
  void deliver(const std::uint8_t* data, std::size_t n, Clock::time_point arrival);
  void cancel_retry() noexcept;
  bool stopped() const { return stopped_; }  // under the lock (inside a guarded body)

  // The one read loop of the stream links (serial, TCP, TCP-listen): reads what `stream` has
  // into a buffer of the link's, delivers each chunk with its arrival time, and reads again,
  // until an error; then `on_error(ec)` decides (retry with backoff, or wait for the next peer).
  // A read of an older connection (gen_ moved on) is dropped.
  template <class Stream, class OnError>
  void read_loop(Stream& stream, OnError on_error) {
    stream.async_read_some(boost::asio::buffer(read_buf_),
                           guarded([this, &stream, on_error, g = gen_](const boost::system::error_code& ec,
                                                                       std::size_t n) mutable {
                             const auto arrival = Clock::now();
                             if (g != gen_) return;
                             if (n > 0) deliver(read_buf_.data(), n, arrival);
                             if (stopped()) return;
                             if (ec) return on_error(ec);
                             read_loop(stream, std::move(on_error));
                           }));
  }

  boost::asio::io_context& io_;
  SourceUri uri_;
  ReconnectPolicy policy_;
  SourceStatus status_;
  boost::asio::steady_timer retry_timer_;
  std::uint64_t gen_ = 0;  // bumped when a connection is torn down; stale handlers compare it
  std::array<std::uint8_t, 4096> read_buf_{};

 private:
  void call_user(const std::function<void()>& fn);

  std::recursive_mutex m_;
  bool started_ = false, stopped_ = false, ever_up_ = false;
  std::chrono::milliseconds next_delay_;
  Source::ChunkHandler on_chunk_;
  Source::StatusHandler on_status_;
  std::exception_ptr user_exception_;
};

// The public face: forwards to the link and stops it when destroyed.
template <class L>
class LinkSource final : public Source {
 public:
  explicit LinkSource(std::shared_ptr<L> link) : link_(std::move(link)) {}
  ~LinkSource() override { link_->stop(); }
  void start(ChunkHandler on_chunk, StatusHandler on_status) override {
    link_->start(std::move(on_chunk), std::move(on_status));
  }
  void stop() override { link_->stop(); }
  const SourceStatus& status() const override { return link_->status(); }

 private:
  std::shared_ptr<L> link_;
};

template <class L, class... A>
std::unique_ptr<Source> make_link_source(A&&... a) {
  return std::make_unique<LinkSource<L>>(std::make_shared<L>(std::forward<A>(a)...));
}

// "host:port", "[v6]:port", ":port" or "port" (host = default_host). Throws furrow::Error
// naming the URI. allow_zero: port 0 (any free port) is accepted.
struct HostPort {
  std::string host;
  unsigned short port = 0;
  std::string text() const;
};
HostPort parse_host_port(const SourceUri& uri, const std::string& default_host, bool allow_zero);

// Rejects query parameters not in `known`, naming the first unknown one.
void check_params(const SourceUri& uri, std::initializer_list<const char*> known);

// An error code as the operator should read it ("connection closed by peer" for EOF).
std::string describe(const boost::system::error_code& ec);

// Sets SO_KEEPALIVE with short probes so a half-open TCP link is noticed in about 30 s.
void enable_keepalive(int fd) noexcept;

// The per-scheme factories (one per file).
std::unique_ptr<Source> make_serial_source(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);
std::unique_ptr<Source> make_tcp_source(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);
std::unique_ptr<Source> make_tcp_listen_source(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);
std::unique_ptr<Source> make_udp_source(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);
std::unique_ptr<Source> make_file_source(boost::asio::io_context&, const SourceUri&, ReconnectPolicy);

}  // namespace furrow::daq::detail
