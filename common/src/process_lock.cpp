#include "furrow/common/process_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "furrow/common/error.hpp"

namespace furrow {
namespace {

std::optional<pid_t> read_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  if (n <= 0) return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(buf, &end, 10);
  if (end == buf || v <= 0) return std::nullopt;
  return static_cast<pid_t>(v);
}

}  // namespace

ProcessLock::ProcessLock(const std::filesystem::path& lock_file, const std::string& what, const std::string& holder)
    : path_(lock_file) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(what + ": cannot open lock file " + path_.string() + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    const auto pid = read_pid(fd_);
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK)
      throw Error(what + ": in use by another " + holder + " (" +
                  (pid ? "pid " + std::to_string(*pid) : std::string("pid unknown")) + "; lock file " +
                  path_.string() + "); stop it first, or give this one its own");
    throw Error(what + ": cannot lock " + path_.string() + ": " + std::strerror(e));
  }
  // Ours now: say so for the next one who asks.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The lock holds without the pid; a second start then says "pid unknown".
  }
}

ProcessLock::~ProcessLock() {
  if (fd_ < 0) return;
  // The file stays (removing it would race a process that just opened it); the lock goes.
  if (::ftruncate(fd_, 0) != 0) {
  }
  ::close(fd_);
}

std::optional<pid_t> ProcessLock::holder(const std::filesystem::path& lock_file) {
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::optional<pid_t> out;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK) out = read_pid(fd).value_or(0);
  else ::flock(fd, LOCK_UN);
  ::close(fd);
  return out;
}

std::filesystem::path database_lock_file(const std::filesystem::path& db) {
  return std::filesystem::path(db.string() + ".lock");
}
std::filesystem::path journal_dir_lock_file(const std::filesystem::path& journal_dir) {
  return journal_dir / ".furrow-serve.lock";
}

}  // namespace furrow
