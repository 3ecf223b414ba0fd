// tcp-listen://127.0.0.1:port — the bridge connects to us. One bridge connection at a time:
// while one is up, a second waits in the listen backlog (its bytes wait in the kernel, none
// are lost) and is accepted when the first drops. `connecting` while waiting for a peer, `up`
// while one is connected; keepalive probes notice a bridge that vanished without a FIN.
// Only a port given: we listen on 127.0.0.1, never on all interfaces by accident.
#include <array>

#include <boost/asio/ip/tcp.hpp>

#include "link_base.hpp"

namespace furrow::daq::detail {
namespace {

using boost::asio::ip::tcp;

std::string endpoint_text(const tcp::endpoint& ep) {
  const auto a = ep.address().to_string();
  return (ep.address().is_v6() ? "[" + a + "]" : a) + ":" + std::to_string(ep.port());
}

class TcpListenLink final : public Link {
 public:
  TcpListenLink(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy, HostPort hp)
      : Link(io, std::move(uri), policy), hp_(std::move(hp)), acceptor_(io), socket_(io) {}

 private:
  void begin() override { listen(); }

  void listen() {
    count_attempt();
    boost::system::error_code ec;
    const auto addr = boost::asio::ip::make_address(hp_.host, ec);
    if (ec) return fail_and_retry(hp_.text() + ": not an IP address to listen on: " + ec.message(), [this] { listen(); });
    const tcp::endpoint ep(addr, hp_.port);
    acceptor_.open(ep.protocol(), ec);
    if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
    if (!ec) acceptor_.bind(ep, ec);
    if (!ec) acceptor_.listen(tcp::acceptor::max_listen_connections, ec);
    if (ec) {
      boost::system::error_code ignore;
      acceptor_.close(ignore);
      return fail_and_retry(hp_.text() + ": cannot listen: " + ec.message(), [this] { listen(); });
    }
    const auto local = acceptor_.local_endpoint(ec);
    status_.local = ec ? hp_.text() : endpoint_text(local);
    set_state(LinkState::connecting);
    accept();
  }

  void accept() {
    acceptor_.async_accept(socket_, guarded([this, g = gen_](const boost::system::error_code& ec) {
      if (g != gen_) return;
      if (ec) {
        boost::system::error_code ignore;
        socket_.close(ignore);
        // EMFILE and friends: try the accept again later; the listening socket stays.
        return fail_and_retry(status_.local + ": accept failed: " + ec.message(), [this] { accept(); },
                              LinkState::connecting);
      }
      boost::system::error_code e2;
      enable_keepalive(socket_.native_handle());
      const auto peer = socket_.remote_endpoint(e2);
      status_.peer = e2 ? std::string("?") : endpoint_text(peer);
      link_up();
      if (!stopped()) read();
    }));
  }

  void read() {
    read_loop(socket_, [this](const boost::system::error_code& ec) { dropped(ec); });
  }

  void dropped(const boost::system::error_code& why) {
    ++gen_;
    boost::system::error_code ignore;
    socket_.close(ignore);
    const std::string err = status_.local + ": peer " + status_.peer + ": " + describe(why);
    status_.peer.clear();
    set_state(LinkState::connecting, err);
    if (!stopped()) accept();
  }

  void close_all() noexcept override {
    ++gen_;
    boost::system::error_code ec;
    acceptor_.close(ec);
    socket_.close(ec);
  }

  HostPort hp_;
  tcp::acceptor acceptor_;
  tcp::socket socket_;
};

}  // namespace

std::unique_ptr<Source> make_tcp_listen_source(boost::asio::io_context& io, const SourceUri& uri,
                                               ReconnectPolicy policy) {
  check_params(uri, {});
  return make_link_source<TcpListenLink>(io, uri, policy, parse_host_port(uri, "127.0.0.1", true));
}

}  // namespace furrow::daq::detail
