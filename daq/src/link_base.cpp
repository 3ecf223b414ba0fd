#include "link_base.hpp"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <algorithm>
#include <charconv>
#include <stdexcept>

#include <boost/asio/error.hpp>
#include <boost/asio/post.hpp>

#include "furrow/common/error.hpp"

namespace furrow::daq::detail {

Link::Link(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy)
    : io_(io), uri_(std::move(uri)), policy_(policy), retry_timer_(io), next_delay_(policy.initial) {
  if (policy_.initial.count() <= 0 || policy_.max < policy_.initial || !(policy_.factor >= 1.0) ||
      policy_.connect_timeout.count() <= 0)
    throw Error(uri_.text + ": reconnect policy: need initial > 0, max >= initial, factor >= 1, connect_timeout > 0");
  status_.uri = uri_.text;
  status_.state = LinkState::connecting;
  status_.state_since = Clock::now();
}

void Link::start(Source::ChunkHandler on_chunk, Source::StatusHandler on_status) {
  std::lock_guard lk(m_);
  if (started_) throw std::logic_error(uri_.text + ": Source::start() called twice");
  started_ = true;
  on_chunk_ = std::move(on_chunk);
  on_status_ = std::move(on_status);
  boost::asio::post(io_, guarded([this] { begin(); }));
}

void Link::stop() {
  {
    std::lock_guard lk(m_);
    if (stopped_) return;
    stopped_ = true;
  }
  if (io_.get_executor().running_in_this_thread()) {
    cancel_retry();
    close_all();
  } else {
    // Asio objects belong to the io thread; the posted handler keeps the link alive.
    boost::asio::post(io_, [self = shared_from_this()] {
      self->cancel_retry();
      self->close_all();
    });
  }
}

void Link::cancel_retry() noexcept {
  boost::system::error_code ec;
  retry_timer_.cancel(ec);
}

void Link::call_user(const std::function<void()>& fn) {
  try {
    fn();
  } catch (...) {
    if (!user_exception_) user_exception_ = std::current_exception();
  }
}

void Link::notify() {
  if (stopped_ || !on_status_) return;
  call_user([this] { on_status_(status_); });
}

void Link::set_state(LinkState s, std::string error) {
  if (s != status_.state) {
    status_.state = s;
    status_.state_since = Clock::now();
  }
  if (!error.empty()) {
    status_.last_error = std::move(error);
    status_.last_error_at = Clock::now();
  }
  notify();
}

void Link::link_up() {
  if (ever_up_) ++status_.reconnects;
  ever_up_ = true;
  // The backoff is reset by the first chunk, not here: a device that opens and then fails
  // at once (a pty whose master is gone) must not be reopened at full speed.
  set_state(LinkState::up);
}

void Link::fail_and_retry(const std::string& error, std::function<void()> retry, LinkState s) {
  set_state(s, error);
  if (stopped_) return;
  const auto delay = next_delay_;
  next_delay_ = std::min(policy_.max, std::chrono::milliseconds(static_cast<std::int64_t>(
                                          static_cast<double>(next_delay_.count()) * policy_.factor)));
  retry_timer_.expires_after(delay);
  retry_timer_.async_wait(guarded([retry = std::move(retry)](const boost::system::error_code& ec) {
    if (!ec) retry();
  }));
}

void Link::deliver(const std::uint8_t* data, std::size_t n, Clock::time_point arrival) {
  status_.bytes += n;
  ++status_.chunks;
  next_delay_ = policy_.initial;
  if (stopped_ || !on_chunk_) return;
  call_user([&] { on_chunk_(std::span<const std::uint8_t>(data, n), arrival); });
}

std::string HostPort::text() const {
  return (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

HostPort parse_host_port(const SourceUri& uri, const std::string& default_host, bool allow_zero) {
  const std::string& t = uri.target;
  HostPort hp;
  std::string port;
  if (!t.empty() && t.front() == '[') {
    const auto close = t.find(']');
    if (close == std::string::npos || close + 1 >= t.size() || t[close + 1] != ':')
      throw Error(uri.text + ": expected [address]:port");
    hp.host = t.substr(1, close - 1);
    port = t.substr(close + 2);
  } else if (const auto colon = t.rfind(':'); colon != std::string::npos) {
    hp.host = t.substr(0, colon);
    port = t.substr(colon + 1);
    if (hp.host.find(':') != std::string::npos)
      throw Error(uri.text + ": write an IPv6 address in brackets, e.g. [::1]:5000");
  } else {
    if (default_host.empty()) throw Error(uri.text + ": expected host:port");
    port = t;
  }
  if (hp.host.empty()) {
    if (default_host.empty()) throw Error(uri.text + ": no host (expected host:port)");
    hp.host = default_host;
  }
  unsigned v = 0;
  const auto [p, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
  if (port.empty() || ec != std::errc() || p != port.data() + port.size() || v > 65535 || (v == 0 && !allow_zero))
    throw Error(uri.text + ": bad port '" + port + "' (expected " + (allow_zero ? "0" : "1") + "..65535)");
  hp.port = static_cast<unsigned short>(v);
  return hp;
}

void check_params(const SourceUri& uri, std::initializer_list<const char*> known) {
  for (const auto& kv : uri.query) {
    const std::string& k = kv.first;  // a named reference: clang 14 cannot capture a structured binding
    if (std::none_of(known.begin(), known.end(), [&](const char* n) { return k == n; })) {
      std::string list;
      for (const char* n : known) list += (list.empty() ? "" : ", ") + std::string(n);
      throw Error(uri.text + ": unknown parameter '" + k + "'" +
                  (list.empty() ? std::string(" (this scheme takes none)") : " (known: " + list + ")"));
    }
  }
}

std::string describe(const boost::system::error_code& ec) {
  if (ec == boost::asio::error::eof) return "connection closed by peer (end of file)";
  if (ec == boost::asio::error::operation_aborted) return "cancelled";
  return ec.message();
}

void enable_keepalive(int fd) noexcept {
  int on = 1, idle = 10, intvl = 5, cnt = 3;
  ::setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &on, sizeof on);
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, sizeof idle);
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &intvl, sizeof intvl);
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &cnt, sizeof cnt);
}

}  // namespace furrow::daq::detail
