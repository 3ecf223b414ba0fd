// tcp://host:port — a TCP/serial bridge we connect to. Resolves (asynchronously), connects
// to the first address that answers, reads; when the peer closes, resets or refuses, or the
// connect takes longer than policy.connect_timeout, the link goes down and we reconnect with
// backoff. Keepalive probes notice a peer that vanished without a word.
#include <array>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "link_base.hpp"

namespace furrow::daq::detail {
namespace {

using boost::asio::ip::tcp;

class TcpLink final : public Link {
 public:
  TcpLink(boost::asio::io_context& io, SourceUri uri, ReconnectPolicy policy, HostPort hp)
      : Link(io, std::move(uri), policy), hp_(std::move(hp)), resolver_(io), socket_(io), deadline_(io) {}

 private:
  void begin() override { connect(); }

  void connect() {
    count_attempt();
    const auto g = gen_;
    deadline_.expires_after(policy_.connect_timeout);
    deadline_.async_wait(guarded([this, g](const boost::system::error_code& ec) {
      if (ec || g != gen_) return;
      teardown();
      fail("connect timed out after " + std::to_string(policy_.connect_timeout.count()) + " ms");
    }));
    resolver_.async_resolve(
        hp_.host, std::to_string(hp_.port), tcp::resolver::numeric_service,
        guarded([this, g](const boost::system::error_code& ec, const tcp::resolver::results_type& results) {
          if (g != gen_) return;
          if (ec) {
            teardown();
            return fail("cannot resolve host: " + ec.message());
          }
          boost::asio::async_connect(socket_, results,
                                     guarded([this, g](const boost::system::error_code& ec, const tcp::endpoint& ep) {
                                       if (g != gen_) return;
                                       if (ec) {
                                         teardown();
                                         return fail(describe(ec));
                                       }
                                       connected(ep);
                                     }));
        }));
  }

  void connected(const tcp::endpoint& ep) {
    boost::system::error_code ec;
    deadline_.cancel(ec);
    enable_keepalive(socket_.native_handle());
    const auto local = socket_.local_endpoint(ec);
    status_.local = ec ? std::string() : local.address().to_string() + ":" + std::to_string(local.port());
    status_.peer = ep.address().to_string() + ":" + std::to_string(ep.port());
    link_up();
    if (!stopped()) read();
  }

  void read() {
    read_loop(socket_, [this](const boost::system::error_code& ec) {
      teardown();
      fail(describe(ec));
    });
  }

  void fail(const std::string& why) {
    status_.local.clear();
    status_.peer.clear();
    fail_and_retry(hp_.text() + ": " + why, [this] { connect(); });
  }

  void teardown() noexcept {
    ++gen_;
    boost::system::error_code ec;
    deadline_.cancel(ec);
    resolver_.cancel();
    socket_.close(ec);
  }

  void close_all() noexcept override { teardown(); }

  HostPort hp_;
  tcp::resolver resolver_;
  tcp::socket socket_;
  boost::asio::steady_timer deadline_;
};

}  // namespace

std::unique_ptr<Source> make_tcp_source(boost::asio::io_context& io, const SourceUri& uri, ReconnectPolicy policy) {
  check_params(uri, {});
  return make_link_source<TcpLink>(io, uri, policy, parse_host_port(uri, "", false));
}

}  // namespace furrow::daq::detail
