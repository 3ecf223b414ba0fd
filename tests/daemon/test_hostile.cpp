// `furrow serve` against what an attacker or an unlucky field day does to it: requests of bad
// bytes mid-run, a second daemon on the same files, a damaged database, a run with no
// samples, and a disk that fills while a run is logged (a real tmpfs).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "daemon/daemon_helpers.hpp"
#include "support/run_command.hpp"

using namespace furrow;
using namespace furrow::testing;
using namespace furrow::testing::daemon_helpers;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

// Polls /api/status until `pred` holds (or the time is up); returns the last status.
template <class Pred>
json wait_status(const Daemon& d, Pred pred, std::chrono::seconds timeout = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  json st;
  while (std::chrono::steady_clock::now() < deadline) {
    st = api(d, "GET", "/api/status");
    if (pred(st)) return st;
    std::this_thread::sleep_for(50ms);
  }
  return st;
}

}  // namespace

TEST(HostileDaemon, BadBytesInRequestsMidRunLeaveTheRunLogging) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon d(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  const std::int64_t id =
      api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}}, 201)["id"];
  boost::asio::io_context io;
  auto sock = connect_collector(io, port);
  Collector c(220, 2.0);
  auto write = [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); };
  auto none = [](std::size_t) { return false; };
  std::size_t sent = c.send(c.frames() / 2, write, none);
  // The request that used to end the daemon (exit 70, the run left interrupted), and its kin.
  for (const char* target : {"/api/%ff", "/api/runs?depth_mm=%fe%fe", "/report/depth/%c0%af"}) {
    const auto r = web::http_request(d.endpoint(), "GET", target);
    EXPECT_EQ(r.status, 400) << target << ": " << r.body;
    EXPECT_TRUE(json::accept(r.body)) << "the answer is valid JSON: " << r.body;
  }
  auto r = web::http_request(d.endpoint(), "POST", "/api/runs", R"({"depth_setpoint_mm": 1e999, "speed_setpoint_mps": 1})");
  EXPECT_EQ(r.status, 400);
  EXPECT_NE(r.body.find("depth_setpoint_mm"), std::string::npos) << r.body;
  r = web::http_request(d.endpoint(), "POST", "/api/runs", "{\"name\": \"\xff\", \"depth_setpoint_mm\": 220}");
  EXPECT_EQ(r.status, 400);
  sent += c.send(c.frames() - c.frames() / 2, write, none);
  EXPECT_TRUE(wait_committed(d, static_cast<std::int64_t>(sent)));
  const auto stopped = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  EXPECT_EQ(stopped["state"], "complete");
  EXPECT_EQ(stopped["sample_count"].get<std::size_t>(), sent) << "no sample lost to the hostile requests";
}

TEST(HostileDaemon, ASecondDaemonOnTheSameDatabaseOrJournalIsRefusedNamingThePid) {
  TempDir dir;
  const auto port = free_tcp_port();
  Daemon first(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve.log"));
  const std::int64_t id = api(first, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  const std::string pid = std::to_string(first.pid());
  // The same database, another journal folder: it would take the open run over.
  auto r = run_command("timeout 20 " + F + " serve --db " + dir.file("f.db") + " --journal-dir " + dir.file("j2") + " --port 0 --no-worker", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("database " + dir.file("f.db") + ": in use by another furrow serve (pid " + pid), std::string::npos)
      << r.err;
  // The same journal folder, another database.
  r = run_command("timeout 20 " + F + " serve --db " + dir.file("g.db") + " --journal-dir " + dir.file("journal") + " --port 0 --no-worker", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("journal folder " + dir.file("journal") + ": in use by another furrow serve (pid " + pid),
            std::string::npos)
      << r.err;
  // The first daemon's run was not touched.
  EXPECT_EQ(api(first, "GET", "/api/runs/" + std::to_string(id))["state"], "open");
  EXPECT_TRUE(api(first, "GET", "/api/status")["recovered"].empty());
  // Redecoding the run being logged is refused too.
  r = run_command(F + " redecode " + std::to_string(id) + " --db " + dir.file("f.db"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("being logged by furrow serve (pid " + pid), std::string::npos) << r.err;
  // Once the first one stops, the lock is free.
  first.stop(SIGTERM);
  Daemon second(F, base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(port)), dir.file("serve2.log"));
  EXPECT_EQ(api(second, "GET", "/api/runs/" + std::to_string(id))["state"], "interrupted");
}

TEST(HostileDaemon, ADamagedDatabaseIsRefusedAtStartWithTheWayToRecover) {
  TempDir dir;
  const std::string db = dir.file("f.db");
  auto r = run_command(F + " collector-sim --duration-s 120 --out " + dir.file("r.bin") + " && " + F + " replay " +
                           dir.file("r.bin") + " --db " + db + " --depth-mm 220 --speed-mps 1 --no-queue",
                       dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto size = std::filesystem::file_size(db);
  ASSERT_GT(size, 200u * 1024) << "big enough to have pages in the middle";
  {
    // 8 KB of garbage two pages into the middle of the file, page-aligned.
    std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
    std::mt19937 gen(7);
    std::string junk(8192, '\0');
    for (auto& ch : junk) ch = static_cast<char>(gen());
    f.seekp(static_cast<std::streamoff>(size / 2 / 4096 * 4096));
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const auto before = std::filesystem::last_write_time(db);
  r = run_command("timeout 20 " + F + " serve --db " + db + " --journal-dir " + dir.file("j") + " --port 0 --no-worker", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(db + ": the database is damaged (quick_check:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("furrow replay JOURNAL.frj"), std::string::npos) << "names the way to recover: " << r.err;
  EXPECT_NE(r.err.find("Failure modes"), std::string::npos);
  EXPECT_EQ(std::filesystem::last_write_time(db), before) << "nothing written to the damaged file";
  // The same with the full check.
  r = run_command("timeout 20 " + F + " serve --db " + db + " --journal-dir " + dir.file("j") + " --port 0 --no-worker --integrity-check", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("(integrity_check:"), std::string::npos) << r.err;
}

TEST(HostileDaemon, AnEmptyLiveRunIsStoredAsSuchAndQueuesNothing) {
  TempDir dir;
  auto args = base_args(dir, "tcp-listen://127.0.0.1:" + std::to_string(free_tcp_port()));
  Daemon d(F, args, dir.file("serve.log"));
  const std::int64_t id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}}, 201)["id"];
  const auto stopped = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
  EXPECT_EQ(stopped["state"], "complete");
  EXPECT_EQ(stopped["sample_count"], 0);
  EXPECT_TRUE(stopped["mean_draft_n"].is_null());
  EXPECT_TRUE(api(d, "GET", "/api/jobs", nullptr, 200).empty()) << "no simulation for a run with no samples";
}

// A real tmpfs of 4 MiB holds the journal folder and the database. It is filled up while a
// run is logged, then freed. What must be true: the status shows the journal's failure for as
// long as it lasts, nothing decoded is lost from the store, the run's journal losses say what
// the journal missed, and redecode will not silently replace the run with the journal's fewer
// samples.
TEST(HostileDaemon, AFullDiskShowsInTheStatusLosesNothingCommittedAndIsRecordedAsAJournalLoss) {
  TempDir dir;
  const auto fs = dir.path() / "fs";
  std::filesystem::create_directories(fs);
  if (::mount("tmpfs", fs.c_str(), "tmpfs", 0, "size=4m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno) << "; needs root): the full-disk test is skipped";
  struct Unmount {
    std::filesystem::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{fs};
  const auto port = free_tcp_port();
  const std::string db = (fs / "f.db").string();
  std::vector<std::string> args = {"--source", "tcp-listen://127.0.0.1:" + std::to_string(port), "--db", db,
                                   "--journal-dir", (fs / "journal").string(), "--port", "0", "--no-worker"};
  std::int64_t id = 0;
  std::size_t sent = 0;
  json during, after;
  {
    Daemon d(F, args, dir.file("serve.log"));
    id = api(d, "POST", "/api/runs", {{"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"tare_window_s", 0.5}},
             201)["id"];
    boost::asio::io_context io;
    auto sock = connect_collector(io, port);
    Collector c(220, 8.0);
    auto write = [&](const std::vector<std::uint8_t>& b) { boost::asio::write(sock, boost::asio::buffer(b)); };
    auto none = [](std::size_t) { return false; };
    sent += c.send(150, write, none);
    ASSERT_TRUE(wait_committed(d, static_cast<std::int64_t>(sent)));
    // Fill the file system to the last byte.
    const auto filler = fs / "filler";
    {
      const int fd = ::open(filler.c_str(), O_WRONLY | O_CREAT, 0644);
      ASSERT_GE(fd, 0);
      std::vector<char> block(4096, 'x');
      while (::write(fd, block.data(), block.size()) > 0) {
      }
      while (::write(fd, block.data(), 1) > 0) {
      }
      ::close(fd);
    }
    sent += c.send(250, write, none);
    during = wait_status(d, [](const json& st) { return !st["journal"]["error"].is_null(); });
    // Appends keep landing in stdio's buffer meanwhile: no later append may clear the error,
    // however the polls fall between chunks and flushes.
    for (int k = 0; k < 25; ++k) {
      sent += c.send(4, write, none);
      const auto st = api(d, "GET", "/api/status");
      EXPECT_FALSE(st["journal"]["error"].is_null()) << "poll " << k << ": a later append cleared a failed sync";
    }
    std::filesystem::remove(filler);
    sent += c.send(200, write, none);
    after = wait_status(d, [](const json& st) { return st["journal"]["error"].is_null() && st["store"]["error"].is_null(); });
    sent += c.send(100, write, none);
    EXPECT_TRUE(wait_committed(d, static_cast<std::int64_t>(sent)));
    const auto stopped = api(d, "POST", "/api/runs/" + std::to_string(id) + "/stop", nullptr, 200);
    EXPECT_EQ(stopped["sample_count"].get<std::size_t>(), sent) << "every sample decoded was committed in the end";
    ASSERT_FALSE(stopped["journal_losses"].empty()) << stopped.dump(2);
    const auto& loss = stopped["journal_losses"][0];
    EXPECT_GT(loss["chunks"].get<std::int64_t>(), 0);
    EXPECT_GT(loss["bytes"].get<std::int64_t>(), 0);
    EXPECT_FALSE(loss["ended_at"].is_null()) << "the loss ended when the journal wrote again";
    EXPECT_NE(loss["error"].get<std::string>().find("No space left on device"), std::string::npos) << loss.dump();
  }
  ASSERT_FALSE(during["journal"]["error"].is_null()) << "the status showed the journal failing: " << during.dump(2);
  EXPECT_FALSE(during["journal"]["failing_since"].is_null());
  EXPECT_GT(during["journal"]["chunks_lost"].get<std::int64_t>(), 0);
  EXPECT_TRUE(after["journal"]["error"].is_null()) << "and the error cleared once a sync succeeded: " << after.dump(2);
  EXPECT_TRUE(after["journal"]["failing_since"].is_null());
  // The journal now gives fewer samples than the run holds: redecode refuses, and changes
  // nothing, unless forced.
  auto r = run_command(F + " redecode " + std::to_string(id) + " --db " + db, dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("nothing was replaced"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos);
  r = run_command(F + " runs --db " + db + " --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)[0]["sample_count"].get<std::size_t>(), sent);
  r = run_command(F + " redecode " + std::to_string(id) + " --db " + db + " --force", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_LT(json::parse(r.out)["sample_count"].get<std::size_t>(), sent);
}
