#pragma once
// furrow serve as a systemd service (packaging/furrow.service, Type=notify): READY once the HTTP
// API is accepting, WATCHDOG pings from the event loop (so a stuck loop is restarted), STOPPING
// at shutdown; all no-ops when NOTIFY_SOCKET is not set. And the syslog level prefixes journald
// reads from a service's stderr ("<3>" error ... "<6>" info), only when stderr is the journal.
#include <chrono>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "furrow/common/journal_level.hpp"

namespace furrow::app {

class ServiceNotifier {
 public:
  explicit ServiceNotifier(boost::asio::io_context& io);
  // Posts READY=1 (with STATUS) to run as the loop's first handler: by then the listening socket
  // is open and the loop serves it, so a client told "ready" gets its answer. Starts the
  // watchdog pings if the service manager asked for them (WatchdogSec).
  void ready_when_serving(const std::string& status);
  void stopping();
  bool under_service_manager() const { return enabled_; }

 private:
  void ping();
  boost::asio::io_context& io_;
  boost::asio::steady_timer timer_;
  std::chrono::microseconds watchdog_{0};
  bool enabled_ = false, stopped_ = false;
};

// "<N>" when stderr goes to the journal, else "" (furrow/common/journal_level.hpp).
using furrow::journal_prefix;

}  // namespace furrow::app
