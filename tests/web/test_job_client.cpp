// A worker's claim over HTTP (HttpJobSource) against a fake daemon on loopback that answers
// every request as the test says: a claim whose `files` name anything but the job's own files
// (a climb out of the folder, an absolute path, another job's replica, a control byte, a
// number) or whose `preset_json` is not an object is released back at once, nothing is written
// anywhere, and the error names the bad entry with its control bytes written out. The fake
// serves any file name it is asked for, so a worker that trusted the names would write them.
#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "furrow/common/error.hpp"
#include "furrow/common/text.hpp"
#include "furrow/web/job_client.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
namespace http = boost::beast::http;
using nlohmann::json;

namespace {

const std::string kLease = "lab-pc#5f0c2a";

// One thread, one connection at a time, every request answered: the claim with `claim`, a
// file with its own name as bytes, a release with 200 (and counted).
struct FakeDaemon {
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor acceptor{io, {boost::asio::ip::make_address("127.0.0.1"), 0}};
  std::mutex mutex;
  json claim;
  std::vector<std::string> targets, released_leases;
  std::atomic<bool> stopping{false};
  std::thread thread;
  explicit FakeDaemon(json claim_reply) : claim(std::move(claim_reply)) {
    thread = std::thread([this] {
      while (!stopping) {
        boost::system::error_code ec;
        boost::asio::ip::tcp::socket s(io);
        acceptor.accept(s, ec);
        if (ec || stopping) return;
        boost::beast::flat_buffer buf;
        for (;;) {
          http::request<http::string_body> req;
          http::read(s, buf, req, ec);
          if (ec) break;
          http::response<http::string_body> res{http::status::ok, req.version()};
          res.keep_alive(req.keep_alive());
          const std::string target(req.target());
          {
            std::lock_guard<std::mutex> lock(mutex);
            targets.push_back(target);
            if (target == "/api/jobs/claim") {
              res.body() = claim.dump();
            } else if (target.find("/release") != std::string::npos) {
              released_leases.push_back(json::parse(req.body()).value("lease", ""));
              res.body() = "{}";
            } else if (target.find("/files/") != std::string::npos) {
              res.body() = "bytes of " + target;
            } else {
              res.result(http::status::not_found);
            }
          }
          res.prepare_payload();
          http::write(s, res, ec);
          if (ec || !req.keep_alive()) break;
        }
      }
    });
  }
  furrow::web::Endpoint endpoint() const {
    furrow::web::Endpoint ep;
    ep.host = "127.0.0.1";
    ep.port = acceptor.local_endpoint().port();
    return ep;
  }
  ~FakeDaemon() {
    stopping = true;
    boost::system::error_code ec;
    boost::asio::ip::tcp::socket poke(io);
    poke.connect(acceptor.local_endpoint(), ec);  // wakes the blocking accept
    thread.join();
  }
};

json claim_reply(std::int64_t id, const json& files, const json& preset = nullptr) {
  return {{"job", {{"id", id},
                   {"params", {{"kind", "pass"}, {"depth_setpoint_mm", 220}, {"speed_setpoint_mps", 1.0}, {"preset", "quick"}}},
                   {"state", "running"},
                   {"attempts", 1},
                   {"worker", kLease}}},
          {"lease", kLease},
          {"files", files},
          {"preset_json", preset}};
}

// Every regular file under `root`, as paths relative to it.
std::vector<std::string> files_under(const fs::path& root) {
  std::vector<std::string> out;
  if (!fs::exists(root)) return out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (!e.is_directory()) out.push_back(fs::relative(e.path(), root).string());
  return out;
}

}  // namespace

TEST(HttpJobSource, AClaimNamingAnythingButTheJobsOwnFilesIsReleasedAndWritesNothing) {
  furrow::testing::TempDir dir;
  const fs::path results = dir.file("worker/results");  // the worker's --result-dir
  const fs::path outside = dir.file("outside");         // where an absolute name would point
  fs::create_directories(outside);
  struct Case {
    json claim;
    std::string named;  // in the message
  };
  const std::vector<Case> cases = {
      {claim_reply(12, {"job-12.ckpt.h5", "../escape.h5"}), "'../escape.h5', which is not a file of job 12"},
      {claim_reply(12, {"../../outside/job-12.h5"}), "'../../outside/job-12.h5'"},
      {claim_reply(12, {(outside / "abs.h5").string()}), "'" + (outside / "abs.h5").string() + "'"},
      {claim_reply(12, {"job-7-r2.h5"}), "'job-7-r2.h5', which is not a file of job 12"},
      {claim_reply(12, {"job-12.h5/../job-12.h5"}), "'job-12.h5/../job-12.h5'"},
      {claim_reply(12, {"job-12.h5\n\x1b[2Jjob-12.h5"}), "'job-12.h5\\n\\x1b[2Jjob-12.h5'"},
      {claim_reply(12, {std::string("job-12.h5\0x", 11)}), "'job-12.h5\\0x'"},
      {claim_reply(12, {"job-12.h5", 12}), "'files' holds 12, not a file name"},
      {claim_reply(12, "job-12.h5"), "'files' is not a list"},
      {claim_reply(12, json::array(), "quick"), "'preset_json' is string, not an object"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.claim["files"].dump());
    FakeDaemon daemon(c.claim);
    furrow::web::HttpJobSource source(daemon.endpoint(), "lab-pc", results);
    std::string error;
    try {
      source.claim();
      ADD_FAILURE() << "the claim was taken";
    } catch (const furrow::Error& e) {
      error = e.what();
    }
    EXPECT_NE(error.find(c.named), std::string::npos) << error;
    EXPECT_NE(error.find("nothing written, the job released"), std::string::npos) << error;
    for (const char ch : error) EXPECT_FALSE(static_cast<unsigned char>(ch) < 0x20) << "a raw control byte in: " << error;
    EXPECT_TRUE(files_under(dir.path()).empty()) << "written: " << files_under(dir.path()).front();
    EXPECT_FALSE(fs::exists(dir.path().parent_path() / "escape.h5"));
    std::lock_guard<std::mutex> lock(daemon.mutex);
    EXPECT_EQ(daemon.released_leases, std::vector<std::string>{kLease});
    for (const auto& t : daemon.targets) EXPECT_EQ(t.find("/files/"), std::string::npos) << "downloaded " << t;
  }
}

TEST(HttpJobSource, AClaimOfTheJobsOwnFilesDownloadsThemAndTheCheckpointIsResumedFrom) {
  furrow::testing::TempDir dir;
  const fs::path results = dir.file("results");
  fs::create_directories(results);
  std::ofstream(results / "job-12-r3.h5") << "a stale replica of another attempt";
  std::ofstream(results / "job-120.h5") << "another job's";
  FakeDaemon daemon(claim_reply(12, {"job-12.ckpt.h5", "job-12-r2.h5", "job-12-r2.ckpt.h5"}, {{"density", 1800}}));
  furrow::web::HttpJobSource source(daemon.endpoint(), "lab-pc", results);
  const auto job = source.claim();
  ASSERT_TRUE(job);
  EXPECT_EQ(job->worker, kLease);
  EXPECT_EQ(job->checkpoint_path, (fs::absolute(results) / "job-12.ckpt.h5").string());
  EXPECT_EQ(job->params.preset, (fs::absolute(results) / "job-12.preset.json").string());
  auto names = files_under(results);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"job-12-r2.ckpt.h5", "job-12-r2.h5", "job-12.ckpt.h5", "job-12.preset.json", "job-120.h5"}));
  std::ifstream in(results / "job-12-r2.h5");
  std::string bytes;
  std::getline(in, bytes);
  EXPECT_EQ(bytes, "bytes of /api/jobs/12/files/job-12-r2.h5?lease=lab-pc%235f0c2a");
  std::lock_guard<std::mutex> lock(daemon.mutex);
  EXPECT_TRUE(daemon.released_leases.empty());
}

TEST(PrintableText, ControlBytesAreWrittenOutAndTheRestKept) {
  EXPECT_EQ(furrow::printable_text(std::string("a\0b\x01\t\n\r\x7f", 8)), "a\\0b\\x01\\t\\n\\r\\x7f");
  EXPECT_EQ(furrow::printable_text("\xC2\x9B" "31m \xC2\xB5V \xF0\x9F\x9A\x9C \\x"), "\\u009b31m \xC2\xB5V \xF0\x9F\x9A\x9C \\x");
  EXPECT_EQ(furrow::printable_text("\xFF"), "\xEF\xBF\xBD");
}
