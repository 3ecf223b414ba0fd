// `furrow run start|stop|status` against the real daemon on loopback: the options before or
// after the action, the plain-text answers (aligned `label: value` lines, units, no float
// noise) and `--json`, the daemon's own answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <regex>
#include <sstream>

#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "daemon/daemon_helpers.hpp"
#include "support/daemon.hpp"
#include "support/doc_blocks.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"

using namespace furrow;
using namespace furrow::testing;
using namespace furrow::testing::daemon_helpers;
using nlohmann::json;

namespace {

// Every line is `label:` then at least two spaces, the values starting in one column; returns
// the labels.
std::vector<std::string> expect_aligned_lines(const std::string& text) {
  std::vector<std::string> labels;
  std::istringstream in(text);
  std::string line;
  std::size_t column = 0;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    EXPECT_NE(colon, std::string::npos) << "'" << line << "' in\n" << text;
    if (colon == std::string::npos) continue;
    labels.push_back(line.substr(0, colon));
    const auto value = line.find_first_not_of(' ', colon + 1);
    EXPECT_GE(value, colon + 3) << "'" << line << "'";
    if (column == 0) column = value;
    EXPECT_EQ(value, column) << "'" << line << "' is not aligned in\n" << text;
  }
  EXPECT_FALSE(labels.empty()) << text;
  return labels;
}

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

// The collector's frames of `duration_s` written at once (the daemon reads whatever arrives).
std::size_t send_frames(unsigned short port, double duration_s) {
  boost::asio::io_context io;
  auto sock = connect_collector(io, port);
  Collector c(220, duration_s);
  std::vector<std::uint8_t> all, one;
  std::size_t n = 0;
  while (one.clear(), c.sim->next(one)) {
    all.insert(all.end(), one.begin(), one.end());
    ++n;
  }
  boost::asio::write(sock, boost::asio::buffer(all));
  return n;
}

std::string fixed(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

TEST(RunCli, OptionsBeforeOrAfterTheActionAndPlainTextOrJson) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  const std::string url = " --url " + d.url();

  // The options after the action (issue 39: this was refused).
  auto r = run_command(F + " run start" + url + " --depth-mm 220 --speed-mps 1 --tare-s 0.5 --name 'cli 220'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const long long id = std::stoll(r.out);

  // Status as text (the options before the action), then as the daemon's JSON.
  r = run_command(F + " run" + url + " status", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  auto labels = expect_aligned_lines(r.out);
  for (const char* l : {"link", "receiving", "frames", "open run", "journal", "store"}) EXPECT_TRUE(has(labels, l)) << l << "\n" << r.out;
  EXPECT_NE(r.out.find("open run:"), std::string::npos);
  EXPECT_NE(r.out.find(std::to_string(id) + ": 0 samples (0 committed)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames/s"), std::string::npos) << r.out;
  r = run_command(F + " run status --json" + url, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["open_run"]["id"], id) << r.out;

  const auto sent = send_frames(port, 3.0);
  ASSERT_TRUE(wait_committed(d, static_cast<std::int64_t>(sent)));

  // Stop as text: the summary's lines with their units, every number to a few places.
  r = run_command(F + " run" + url + " stop", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  labels = expect_aligned_lines(r.out);
  for (const char* l : {"run", "started", "set-points", "samples", "tare window", "mean draft", "draft sd", "peak-to-peak", "frames"})
    EXPECT_TRUE(has(labels, l)) << l << "\n" << r.out;
  EXPECT_FALSE(std::regex_search(r.out, std::regex("[0-9]\\.[0-9]{4,}"))) << "float noise in\n" << r.out;
  const auto run = api(d, "GET", "/api/runs/" + std::to_string(id), nullptr, 200);
  const std::string window = fixed(run["mean_draft_n"].get<double>(), 1) + " N over the steady window " +
                             fixed(run["steady_start_s"].get<double>(), 2) + " s to " + fixed(run["steady_end_s"].get<double>(), 2) + " s (MSER-5)";
  EXPECT_NE(r.out.find(window), std::string::npos) << window << " in\n" << r.out;
  EXPECT_NE(r.out.find("220 mm, 1.00 m/s, repeat 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::to_string(sent) + " over "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"cli 220\", complete"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 lost, 0 CRC failures"), std::string::npos) << r.out;
  // The README's example has these lines (a link gap or a journal loss adds its own).
  auto doc_labels = expect_aligned_lines(doc_block("README.md", "run-stop-example"));
  std::erase_if(labels, [](const std::string& l) { return l == "link gaps" || l == "journal losses"; });
  EXPECT_EQ(labels, doc_labels);

  // The old order for start, --json after the action for stop: the run as the API answers it.
  r = run_command(F + " run" + url + " start --depth-mm 180 --speed-mps 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const long long second = std::stoll(r.out);
  EXPECT_EQ(second, id + 1);
  r = run_command(F + " run stop " + std::to_string(second) + url + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto stopped = json::parse(r.out);
  EXPECT_EQ(stopped["id"], second);
  EXPECT_EQ(stopped["state"], "complete");
  EXPECT_TRUE(stopped.contains("gaps")) << r.out;

  // A missing option is named, whichever the order.
  r = run_command(F + " run start" + url + " --speed-mps 1", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--depth-mm"), std::string::npos) << r.err;
}
