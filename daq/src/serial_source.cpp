// serial:///dev/ttyUSB0?baud=115200 — the ZigBee bridge's USB serial port, 8N1, no flow
// control. Asio opens the device O_NONBLOCK|O_NOCTTY and puts it in raw mode; we add an
// advisory flock so two readers never split the stream. A device that is missing, busy or
// forbidden, or that fails mid-stream (EIO when a USB adapter is pulled or a pty's master
// closes, EOF), takes the link down and it is reopened with backoff.
#include <sys/file.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include <boost/asio/serial_port.hpp>

#include "furrow/common/error.hpp"
#include "link_base.hpp"

namespace furrow::daq::detail {
namespace {

constexpr unsigned kBauds[] = {9600, 19200, 38400, 57600, 115200};

class SerialLink final : public Link {
 public:
  SerialLink(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy, std::string device, unsigned baud)
      : Link(io, std::move(uri), policy), device_(std::move(device)), baud_(baud), port_(io) {}

 private:
  void begin() override { open(); }

  void open() {
    count_attempt();
    boost::system::error_code ec;
    port_.open(device_, ec);
    if (!ec && ::flock(port_.native_handle(), LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      close_port();
      return fail(e == EWOULDBLOCK ? "device is busy (opened by another furrow or program holding a lock)"
                                   : std::strerror(e));
    }
    using B = boost::asio::serial_port_base;
    if (!ec) port_.set_option(B::baud_rate(baud_), ec);
    if (!ec) port_.set_option(B::character_size(8), ec);
    if (!ec) port_.set_option(B::parity(B::parity::none), ec);
    if (!ec) port_.set_option(B::stop_bits(B::stop_bits::one), ec);
    if (!ec) port_.set_option(B::flow_control(B::flow_control::none), ec);
    if (ec) {
      close_port();
      return fail(ec.value() == ENOTTY
                      ? "not a serial device (" + ec.message() + ")"
                      : ec.message());
    }
    link_up();
    if (!stopped()) read();
  }

  void fail(const std::string& why) {
    fail_and_retry(device_ + ": " + why, [this] { open(); });
  }

  void read() {
    read_loop(port_, [this](const boost::system::error_code& ec) {
      close_port();
      fail(ec == boost::asio::error::eof ? "device closed (end of file)" : ec.message());
    });
  }

  void close_port() noexcept {
    ++gen_;
    boost::system::error_code ec;
    port_.close(ec);  // releases the flock with the descriptor
  }

  void close_all() noexcept override { close_port(); }

  std::string device_;
  unsigned baud_;
  boost::asio::serial_port port_;
};

}  // namespace

std::unique_ptr<Source> make_serial_source(boost::asio::io_context& io, const SourceUri& uri, ReconnectPolicy policy) {
  check_params(uri, {"baud"});
  if (uri.target.empty() || uri.target.front() != '/')
    throw Error(uri.text + ": the device must be an absolute path, e.g. serial:///dev/ttyUSB0");
  unsigned baud = 115200;
  if (const auto it = uri.query.find("baud"); it != uri.query.end()) {
    const std::string& v = it->second;
    unsigned b = 0;
    bool ok = !v.empty() && v.size() <= 7 && v.find_first_not_of("0123456789") == std::string::npos;
    if (ok) b = static_cast<unsigned>(std::stoul(v));
    ok = ok && std::find(std::begin(kBauds), std::end(kBauds), b) != std::end(kBauds);
    if (!ok)
      throw Error(uri.text + ": parameter 'baud': '" + v + "' is not a supported rate (9600, 19200, 38400, 57600, 115200)");
    baud = b;
  }
  return make_link_source<SerialLink>(io, uri, policy, uri.target, baud);
}

}  // namespace furrow::daq::detail
