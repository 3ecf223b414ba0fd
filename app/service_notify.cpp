#include "service_notify.hpp"

#include <systemd/sd-daemon.h>

#include <cstdint>
#include <cstdlib>

#include <boost/asio/post.hpp>

namespace furrow::app {

ServiceNotifier::ServiceNotifier(boost::asio::io_context& io) : io_(io), timer_(io) {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket && *socket;
  std::uint64_t usec = 0;
  // > 0: WATCHDOG_USEC is set (and WATCHDOG_PID, if set, is this process).
  if (enabled_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::ready_when_serving(const std::string& status) {
  if (!enabled_) return;
  boost::asio::post(io_, [this, status] {
    sd_notify(0, ("READY=1\nSTATUS=" + status).c_str());
    if (watchdog_.count() > 0) ping();
  });
}

void ServiceNotifier::ping() {
  if (stopped_) return;
  sd_notify(0, "WATCHDOG=1");
  // Twice per period, as sd_watchdog_enabled(3) advises: one late ping is not a restart.
  timer_.expires_after(watchdog_ / 2);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) ping();
  });
}

void ServiceNotifier::stopping() {
  stopped_ = true;
  timer_.cancel();
  if (enabled_) sd_notify(0, "STOPPING=1");
}

}  // namespace furrow::app
