#pragma once
// Debian's chromium, headless, driven over the DevTools protocol on a pipe
// (--remote-debugging-pipe: commands on fd 3, answers and events on fd 4, each message
// NUL-terminated JSON). Enough for tests: open a page, evaluate script, take a screenshot,
// move the mouse, and collect every console error and uncaught exception.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace furrow::testing {

inline std::string find_chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (access(p, X_OK) == 0) return p;
  return "";
}

inline std::string base64_decode(const std::string& in) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  int bits = 0, acc = 0;
  for (char c : in) {
    const int v = val(c);
    if (v < 0) continue;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

class Chromium {
 public:
  Chromium(const std::string& exe, const std::string& profile_dir, const std::string& log_path, int width = 1280,
           int height = 1000) {
    int to_browser[2], from_browser[2];
    if (pipe(to_browser) != 0 || pipe(from_browser) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      // The browser reads fd 3 and writes fd 4.
      const int r = dup(to_browser[0]), w = dup(from_browser[1]);
      dup2(r, 3);
      dup2(w, 4);
      const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log >= 0) dup2(log, 1), dup2(log, 2);
      for (int fd = 5; fd < 1024; ++fd) close(fd);
      const std::string size = "--window-size=" + std::to_string(width) + "," + std::to_string(height);
      const std::string profile = "--user-data-dir=" + profile_dir;
      std::vector<const char*> argv = {exe.c_str(), "--headless=new", "--no-sandbox", "--disable-gpu",
                                       "--remote-debugging-pipe", "--no-first-run", "--no-default-browser-check",
                                       "--disable-extensions", "--disable-background-networking", "--disable-sync", "--disable-crash-reporter",
                                       "--disable-breakpad",
                                       "--enable-logging=stderr", "--v=0", "--hide-scrollbars",
                                       profile.c_str(), size.c_str(), "about:blank", nullptr};
      execv(exe.c_str(), const_cast<char* const*>(argv.data()));
      _exit(127);
    }
    close(to_browser[0]);
    close(from_browser[1]);
    out_ = to_browser[1];
    in_ = from_browser[0];
    // Attach to the page target with a flat session.
    const auto targets = call("Target.getTargets", nlohmann::json::object(), false);
    std::string target;
    for (const auto& t : targets["targetInfos"])
      if (t["type"] == "page") target = t["targetId"];
    if (target.empty()) target = call("Target.createTarget", {{"url", "about:blank"}}, false)["targetId"];
    session_ = call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}}, false)["sessionId"];
    call("Page.enable");
    call("Runtime.enable");
    call("Log.enable");
    call("Emulation.setDeviceMetricsOverride", {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}});
  }
  ~Chromium() {
    try {
      if (pid_ > 0) call("Browser.close", nlohmann::json::object(), false, std::chrono::seconds(5));
    } catch (...) {
    }
    if (out_ >= 0) close(out_);
    if (in_ >= 0) close(in_);
    if (pid_ > 0) {
      for (int i = 0; i < 50; ++i) {
        if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Chromium(const Chromium&) = delete;
  Chromium& operator=(const Chromium&) = delete;

  // Sends a command and waits for its answer; throws on a protocol error.
  nlohmann::json call(const std::string& method, const nlohmann::json& params = nlohmann::json::object(),
                      bool in_session = true, std::chrono::seconds timeout = std::chrono::seconds(30)) {
    const int id = ++next_id_;
    nlohmann::json msg = {{"id", id}, {"method", method}, {"params", params}};
    if (in_session) msg["sessionId"] = session_;
    std::string s = msg.dump();
    s.push_back('\0');
    for (std::size_t off = 0; off < s.size();) {
      const ssize_t n = write(out_, s.data() + off, s.size() - off);
      if (n <= 0) throw std::runtime_error("chromium: write failed (did it start? see its log)");
      off += static_cast<std::size_t>(n);
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      auto m = next_message(deadline);
      if (!m) throw std::runtime_error("chromium: no answer to " + method);
      if (m->contains("id") && (*m)["id"] == id) {
        if (m->contains("error")) throw std::runtime_error("chromium: " + method + ": " + (*m)["error"].dump());
        return (*m)["result"];
      }
    }
  }

  // Waits for a session event; events seen earlier are kept until asked for.
  std::optional<nlohmann::json> wait_event(const std::string& method, std::chrono::milliseconds timeout) {
    for (auto it = events_.begin(); it != events_.end(); ++it)
      if ((*it)["method"] == method) {
        auto p = (*it)["params"];
        events_.erase(it);
        return p;
      }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      auto m = next_message(deadline);
      if (!m) return std::nullopt;
      if (!events_.empty() && events_.back()["method"] == method) {
        auto p = events_.back()["params"];
        events_.pop_back();
        return p;
      }
    }
  }

  // Opens `url` and waits for its load event.
  void navigate(const std::string& url) {
    drop_events("Page.loadEventFired");
    const auto r = call("Page.navigate", {{"url", url}});
    if (r.contains("errorText")) throw std::runtime_error("chromium: cannot open " + url + ": " + r["errorText"].dump());
    if (!wait_event("Page.loadEventFired", std::chrono::seconds(30))) throw std::runtime_error("chromium: " + url + " did not load");
  }
  void drop_events(const std::string& method) {
    std::erase_if(events_, [&](const nlohmann::json& e) { return e["method"] == method; });
  }

  // The value of a script expression (JSON-serialisable).
  nlohmann::json eval(const std::string& expression) {
    const auto r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    if (r.contains("exceptionDetails")) throw std::runtime_error("chromium: " + expression + ": " + r["exceptionDetails"].dump());
    return r["result"].contains("value") ? r["result"]["value"] : nlohmann::json(nullptr);
  }

  void screenshot(const std::filesystem::path& png) {
    const auto r = call("Page.captureScreenshot", {{"format", "png"}, {"captureBeyondViewport", true}});
    std::filesystem::create_directories(png.parent_path());
    std::ofstream(png, std::ios::binary) << base64_decode(r["data"].get<std::string>());
  }

  void mouse(const std::string& type, double x, double y, int buttons) {
    call("Input.dispatchMouseEvent",
         {{"type", type}, {"x", x}, {"y", y}, {"button", "left"}, {"buttons", buttons}, {"clickCount", type == "mouseMoved" ? 0 : 1}});
  }

  // Console errors, uncaught exceptions and failed loads seen so far, as text.
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  // Reads one message (handling events on the way); nullopt at the deadline.
  std::optional<nlohmann::json> next_message(std::chrono::steady_clock::time_point deadline) {
    for (;;) {
      const auto z = buf_.find('\0');
      if (z != std::string::npos) {
        auto m = nlohmann::json::parse(buf_.substr(0, z));
        buf_.erase(0, z + 1);
        if (!m.contains("id")) note_event(m);
        return m;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{in_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char c[65536];
      const ssize_t n = read(in_, c, sizeof c);
      if (n <= 0) return std::nullopt;
      buf_.append(c, static_cast<std::size_t>(n));
    }
  }
  void note_event(const nlohmann::json& m) {
    const std::string method = m.value("method", "");
    const auto& p = m.contains("params") ? m["params"] : nlohmann::json::object();
    if (method == "Runtime.exceptionThrown") errors_.push_back("exception: " + p["exceptionDetails"].dump());
    if (method == "Runtime.consoleAPICalled" && (p.value("type", "") == "error" || p.value("type", "") == "assert"))
      errors_.push_back("console." + p.value("type", "") + ": " + p["args"].dump());
    if (method == "Log.entryAdded" && p["entry"].value("level", "") == "error")
      errors_.push_back("log: " + p["entry"].value("text", "") + " " + p["entry"].value("url", ""));
    events_.push_back(m);
    if (events_.size() > 2000) events_.pop_front();
  }

  pid_t pid_ = -1;
  int out_ = -1, in_ = -1;
  int next_id_ = 0;
  std::string session_, buf_;
  std::deque<nlohmann::json> events_;
  std::vector<std::string> errors_;
};

}  // namespace furrow::testing
