// `furrow serve` started the way packaging/furrow.service starts it (Type=notify): a notify
// socket of our own stands in for systemd's (an AF_UNIX datagram socket named by NOTIFY_SOCKET,
// the protocol of sd_notify(3)). READY must come only when the API answers, WATCHDOG pings at
// half the period asked for, STOPPING on SIGTERM; log lines carry journald's level prefixes
// when JOURNAL_STREAM says stderr is the journal.
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "daemon_helpers.hpp"

namespace furrow::testing {
namespace {

using namespace daemon_helpers;

class NotifySocket {
 public:
  explicit NotifySocket(const std::string& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    if (fd_ < 0 || bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind " + path);
  }
  ~NotifySocket() { close(fd_); }
  // The next datagram, or "" after the timeout.
  std::string next(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, int(timeout.count())) <= 0) return "";
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, std::size_t(n)) : "";
  }
  // Waits for a datagram containing `what`; returns when it came (or the deadline passed).
  bool wait_for(const std::string& what, std::chrono::milliseconds timeout, std::vector<std::string>* seen = nullptr) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      const std::string m = next(left);
      if (seen && !m.empty()) seen->push_back(m);
      if (m.find(what) != std::string::npos) return true;
    }
    return false;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

TEST(Service, ReadyComesWhenTheApiAnswersThenWatchdogPingsAndStoppingOnSigterm) {
  TempDir dir;
  NotifySocket notify(dir.file("notify"));
  ::setenv("NOTIFY_SOCKET", dir.file("notify").c_str(), 1);
  ::setenv("WATCHDOG_USEC", "1000000", 1);  // WatchdogSec=1: a ping every half second
  ::setenv("JOURNAL_STREAM", "8:12345", 1);
  const std::string udp = "udp://127.0.0.1:" + std::to_string(free_udp_port());
  auto d = std::make_unique<Daemon>(F, base_args(dir, udp), dir.file("serve.log"));
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("JOURNAL_STREAM");

  std::vector<std::string> seen;
  ASSERT_TRUE(notify.wait_for("READY=1", 10s, &seen)) << "no READY";
  // Told "ready": the API answers at once, with no retry.
  const auto status = web::http_request(d->endpoint(), "GET", "/api/status", "");
  EXPECT_EQ(status.status, 200) << status.body;
  EXPECT_NE(seen.back().find("STATUS=listening on http://127.0.0.1:"), std::string::npos) << seen.back();
  // Pings from the loop: at least two within 1.5 s of a 1 s watchdog.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 1500ms));
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 1500ms));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2500ms);

  kill(d->pid(), SIGTERM);
  EXPECT_TRUE(notify.wait_for("STOPPING=1", 10s));
  d.reset();  // waits for the exit
  std::ifstream log(dir.file("serve.log"));
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_NE(text.str().find("<5>furrow serve: stopping"), std::string::npos) << text.str();
}

TEST(Service, WithoutANotifySocketNothingIsSentAndNoPrefixesAreWritten) {
  TempDir dir;
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("JOURNAL_STREAM");
  const std::string udp = "udp://127.0.0.1:" + std::to_string(free_udp_port());
  auto d = std::make_unique<Daemon>(F, base_args(dir, udp), dir.file("serve.log"));
  EXPECT_EQ(web::http_request(d->endpoint(), "GET", "/api/status", "").status, 200);
  kill(d->pid(), SIGTERM);
  d.reset();
  std::ifstream log(dir.file("serve.log"));
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_NE(text.str().find("furrow serve: stopping"), std::string::npos) << text.str();
  EXPECT_EQ(text.str().find("<5>"), std::string::npos) << text.str();
}

}  // namespace
}  // namespace furrow::testing
