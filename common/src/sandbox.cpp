#include "furrow/common/sandbox.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include "furrow/common/error.hpp"

namespace furrow {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif
#else
constexpr bool kAsan = false;
#endif

constexpr std::size_t kKeep = 64 << 10;

// In the child, between fork and exec: only async-signal-safe calls.
[[noreturn]] void exec_child(const std::vector<char*>& argv, const std::vector<char*>& envp, int out_w, int err_w,
                             const SandboxLimits& l) {
  const int null = ::open("/dev/null", O_RDONLY);
  if (null >= 0) ::dup2(null, 0);
  ::dup2(out_w, 1);
  ::dup2(err_w, 2);
  ::close_range(3, ~0u, 0);
  rlimit core{0, 0};
  ::setrlimit(RLIMIT_CORE, &core);
  rlimit cpu{rlim_t(l.cpu_seconds), rlim_t(l.cpu_seconds) + 1};
  ::setrlimit(RLIMIT_CPU, &cpu);
  if (!kAsan) {  // ASan reserves terabytes of shadow address space
    rlimit as{rlim_t(l.address_space_bytes), rlim_t(l.address_space_bytes)};
    ::setrlimit(RLIMIT_AS, &as);
  }
  ::execve(argv[0], argv.data(), envp.data());
  ::_exit(127);
}

void append_bounded(std::string& to, const char* data, std::size_t n) {
  if (to.size() < kKeep) to.append(data, std::min(n, kKeep - to.size()));
}

}  // namespace

std::string SandboxOutcome::how_it_ended() const {
  if (timed_out) return "killed after its time was up";
  if (signal) return "signal " + std::to_string(signal) + " (" + ::strsignal(signal) + ")";
  return "exit status " + std::to_string(exit_code);
}

std::filesystem::path self_executable() { return std::filesystem::read_symlink("/proc/self/exe"); }

SandboxOutcome run_sandboxed(const std::vector<std::string>& args, const SandboxLimits& limits) {
  if (args.empty()) throw Error("sandbox: nothing to run");
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw Error(std::string("sandbox: pipe: ") + std::strerror(errno));
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]), ::close(out[1]);
    throw Error(std::string("sandbox: pipe: ") + std::strerror(errno));
  }
  // Everything the child needs is made before fork: it may allocate nothing afterwards.
  std::vector<std::string> env_strings;
  for (const auto& [k, v] : limits.environment) env_strings.push_back(k + "=" + v);
  for (char** e = environ; *e; ++e) {
    const std::string_view entry(*e);
    bool replaced = false;
    for (const auto& [k, v] : limits.environment) replaced = replaced || entry.substr(0, k.size() + 1) == k + "=";
    if (!replaced) env_strings.emplace_back(entry);
  }
  std::vector<char*> envp;
  for (const auto& e : env_strings) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    for (int fd : {out[0], out[1], err[0], err[1]}) ::close(fd);
    throw Error(std::string("sandbox: fork: ") + std::strerror(errno));
  }
  if (pid == 0) exec_child(argv, envp, out[1], err[1], limits);
  ::close(out[1]);
  ::close(err[1]);
  SandboxOutcome o;
  const auto deadline = std::chrono::steady_clock::now() + limits.wall;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open_pipes = 2;
  while (open_pipes > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      o.timed_out = true;
      ::kill(pid, SIGKILL);
      break;
    }
    if (::poll(fds, 2, int(std::min<long long>(left.count(), 1000))) < 0 && errno != EINTR) break;
    for (auto& p : fds) {
      if (p.fd < 0 || !(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(p.fd, buf, sizeof buf);
      if (n > 0) {
        append_bounded(p.fd == out[0] ? o.out : o.err, buf, std::size_t(n));
      } else if (n == 0 || errno != EINTR) {
        p.fd = -1;
        --open_pipes;
      }
    }
  }
  ::close(out[0]);
  ::close(err[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
  return o;
}

}  // namespace furrow
