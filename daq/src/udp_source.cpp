// udp://127.0.0.1:port — a bridge that sends datagrams. Bind, `up` once bound, each datagram
// is one chunk (the buffer holds the largest datagram, so none is truncated). A receive error
// rebinds with backoff. Only a port given: we bind 127.0.0.1.
#include <sys/socket.h>

#include <vector>

#include <boost/asio/ip/udp.hpp>

#include "link_base.hpp"

namespace furrow::daq::detail {
namespace {

using boost::asio::ip::udp;

class UdpLink final : public Link {
 public:
  UdpLink(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy, HostPort hp)
      : Link(io, std::move(uri), policy), hp_(std::move(hp)), socket_(io), buf_(65536) {}

 private:
  void begin() override { bind(); }

  void bind() {
    count_attempt();
    boost::system::error_code ec;
    const auto addr = boost::asio::ip::make_address(hp_.host, ec);
    if (ec) return fail(hp_.text() + ": not an IP address to bind: " + ec.message());
    const udp::endpoint ep(addr, hp_.port);
    socket_.open(ep.protocol(), ec);
    if (!ec) socket_.bind(ep, ec);
    if (ec) {
      boost::system::error_code ignore;
      socket_.close(ignore);
      return fail(hp_.text() + ": cannot bind: " + ec.message());
    }
    // A burst from the bridge while we are busy must not overflow the socket (best effort:
    // the kernel caps it at net.core.rmem_max).
    socket_.set_option(udp::socket::receive_buffer_size(1 << 20), ec);
    const auto local = socket_.local_endpoint(ec);
    status_.local = ec ? hp_.text() : local.address().to_string() + ":" + std::to_string(local.port());
    link_up();
    if (!stopped()) receive();
  }

  void fail(const std::string& err) {
    fail_and_retry(err, [this] { bind(); });
  }

  void receive() {
    socket_.async_receive_from(boost::asio::buffer(buf_), sender_,
                               guarded([this, g = gen_](const boost::system::error_code& ec, std::size_t n) {
                                 const auto arrival = Clock::now();
                                 if (g != gen_) return;
                                 if (!ec && n > 0) deliver(buf_.data(), n, arrival);
                                 if (stopped()) return;
                                 if (ec) {
                                   ++gen_;
                                   boost::system::error_code ignore;
                                   socket_.close(ignore);
                                   return fail(status_.local + ": receive failed: " + ec.message());
                                 }
                                 receive();
                               }));
  }

  void close_all() noexcept override {
    ++gen_;
    boost::system::error_code ec;
    socket_.close(ec);
  }

  HostPort hp_;
  udp::socket socket_;
  udp::endpoint sender_;
  std::vector<std::uint8_t> buf_;
};

}  // namespace

std::unique_ptr<Source> make_udp_source(boost::asio::io_context& io, const SourceUri& uri, ReconnectPolicy policy) {
  check_params(uri, {});
  return make_link_source<UdpLink>(io, uri, policy, parse_host_port(uri, "127.0.0.1", true));
}

}  // namespace furrow::daq::detail
