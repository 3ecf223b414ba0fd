#pragma once
// Starts the real `furrow serve` as a child process on a free loopback port and stops it.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>

#include "furrow/web/http_client.hpp"

namespace furrow::testing {

inline unsigned short free_tcp_port() {
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor a(io, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}
inline unsigned short free_udp_port() {
  boost::asio::io_context io;
  boost::asio::ip::udp::socket s(io, {boost::asio::ip::make_address("127.0.0.1"), 0});
  return s.local_endpoint().port();
}

class Daemon {
 public:
  // `max_open_files` > 0: the daemon runs under that RLIMIT_NOFILE, soft and hard (`ulimit -n`).
  Daemon(const std::string& exe, std::vector<std::string> args, const std::string& log_path, int max_open_files = 0) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      if (max_open_files > 0) {
        const rlimit r{rlim_t(max_open_files), rlim_t(max_open_files)};
        setrlimit(RLIMIT_NOFILE, &r);
      }
      dup2(fds[1], 1);
      const int err = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (err >= 0) dup2(err, 2);
      close(fds[0]);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(exe.c_str()));
      argv.push_back(const_cast<char*>("serve"));
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
    // The daemon prints "furrow serve: listening on http://127.0.0.1:PORT ..." when ready.
    std::string line;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (line.find('\n') == std::string::npos) {
      pollfd p{out_, POLLIN, 0};
      if (std::chrono::steady_clock::now() > deadline || poll(&p, 1, 200) < 0) break;
      if (p.revents & (POLLIN | POLLHUP)) {
        char c[256];
        const ssize_t n = read(out_, c, sizeof c);
        if (n <= 0) break;
        line.append(c, static_cast<std::size_t>(n));
      }
    }
    const auto at = line.find("http://");
    if (at == std::string::npos) {
      stop(SIGKILL);
      throw std::runtime_error("furrow serve did not start: '" + line + "' (see " + log_path + ")");
    }
    url_ = line.substr(at, line.find(' ', at) - at);
  }
  ~Daemon() { stop(SIGTERM); }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  web::Endpoint endpoint() const { return web::Endpoint::parse(url_); }
  pid_t pid() const { return pid_; }
  const std::string& url() const { return url_; }

  // Sends `sig` and waits for the process; returns its wait status.
  int stop(int sig) {
    if (pid_ <= 0) return 0;
    kill(pid_, sig);
    int status = 0;
    for (int i = 0; i < 100; ++i) {  // up to 10 s, then SIGKILL
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        close(out_);
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
    close(out_);
    return status;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string url_;
};

}  // namespace furrow::testing
