// Workers over HTTP against the real daemon (`furrow serve --no-worker`): the claim's lease
// fences a worker that was taken back (its heartbeat, uploads and completion are 409 and change
// nothing), bad uploads are 4xx and leave the job as it was, a cancel reaches the worker at its
// next heartbeat; then real `furrow worker --url` processes with the real DEM (`test` preset,
// short passes): two racing over the queue, each job done once; one killed with SIGKILL
// mid-job, its job finished once by another worker on another folder, from the checkpoint the
// first uploaded.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "bed_cache.hpp"
#include "queue_helpers.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/h5/h5.hpp"
#include "furrow/store/run_store.hpp"
#include "furrow/web/http_client.hpp"
#include "furrow/web/job_client.hpp"
#include "support/child_process.hpp"
#include "support/daemon.hpp"
#include "support/doc_blocks.hpp"
#include "support/pass_files.hpp"
#include "support/run_command.hpp"
#include "support/temp_dir.hpp"

using namespace std::chrono_literals;
using furrow::testing::ChildProcess;
using furrow::testing::slurp;
using nlohmann::json;
using furrow::testing::job_in;
using furrow::testing::wait_for;

namespace {

const std::string F = FURROW_EXE;
const std::string kToken = "worker-test-token";

// The daemon with its own result folder, no worker of its own, a short stale limit, a 1 MiB
// upload limit and a token (so that every call must carry it).
struct Daemonside {
  furrow::testing::TempDir dir;
  std::string db = dir.file("d.db"), results = dir.file("daemon-results");
  std::unique_ptr<furrow::testing::Daemon> daemon;
  furrow::web::Endpoint ep;
  explicit Daemonside(int stale_after_s, int upload_limit_mb = 1) {
    { furrow::store::RunStore st(db); }
    std::ofstream(dir.file("serve.json")) << json{{"database", db},
                                                  {"journal_dir", dir.file("journal")},
                                                  {"result_dir", results},
                                                  {"worker_stale_after_s", stale_after_s},
                                                  {"worker_upload_limit_mb", upload_limit_mb},
                                                  {"http", {{"port", 0}, {"token", kToken}}}}
                                                 .dump();
    std::ofstream(dir.file("token")) << kToken << "\n";
    daemon = std::make_unique<furrow::testing::Daemon>(
        F, std::vector<std::string>{"--config", dir.file("serve.json"), "--no-worker", "--soil-calibration", "off"},
        dir.file("serve.log"));
    ep = daemon->endpoint();
    ep.token = kToken;
  }
  furrow::web::ClientResponse call(const std::string& method, const std::string& target, const json& body = nullptr,
                                   const std::string& type = "application/json") const {
    return furrow::web::http_request(ep, method, target, body.is_null() ? "" : (body.is_string() ? body.get<std::string>() : body.dump()),
                                     std::chrono::seconds(30), type);
  }
  furrow::web::ClientResponse put(std::int64_t id, const std::string& name, const std::string& lease, const std::string& bytes) const {
    std::string q;
    for (unsigned char c : lease) {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", c);
      q += std::isalnum(c) ? std::string(1, char(c)) : std::string(b);
    }
    return furrow::web::http_request(ep, "PUT", "/api/jobs/" + std::to_string(id) + "/files/" + name + "?lease=" + q, bytes,
                                     std::chrono::seconds(30), "application/x-hdf5");
  }
};

// A small pass checkpoint's bytes (the shape the daemon checks an upload for).
std::string hdf5_bytes(const furrow::testing::TempDir& dir, const std::string& name, double value) {
  const std::string path = dir.file(name);
  furrow::testing::write_valid_checkpoint(path, value);
  return furrow::testing::file_bytes(path);
}

// A valid pass result's bytes for the test's jobs (220 mm, 1 m/s).
std::string result_bytes(const furrow::testing::TempDir& dir, const std::string& name, double mean_n) {
  const std::string path = dir.file(name);
  furrow::testing::valid_pass_result(220, 1.0, mean_n).write(path);
  return furrow::testing::file_bytes(path);
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(HttpWorkerApi, TheLeaseFencesATakenBackWorkerAndBadUploadsChangeNothing) {
  Daemonside s(1);
  const auto id = furrow::testing::enqueue_pass(s.db, 220, 1.0);
  // No token, no claim.
  {
    auto anonymous = s.ep;
    anonymous.token.reset();
    EXPECT_EQ(furrow::web::http_request(anonymous, "POST", "/api/jobs/claim", json{{"worker", "A"}}.dump()).status, 401);
  }
  auto r = s.call("POST", "/api/jobs/claim", {{"worker", "A"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const json claim_a = json::parse(r.body);
  // The documented claim answer has the same keys.
  const json doc_claim = json::parse(furrow::testing::doc_block("docs/api.md", "worker-claim-example"));
  for (const auto& [k, v] : doc_claim.items()) EXPECT_TRUE(claim_a.contains(k)) << k << " documented, not returned";
  for (const auto& [k, v] : claim_a.items()) EXPECT_TRUE(doc_claim.contains(k)) << k << " returned, not documented";
  const std::string lease_a = claim_a["lease"];
  EXPECT_EQ(claim_a["job"]["id"], id);
  EXPECT_EQ(claim_a["files"], json::array());
  EXPECT_EQ(job_in(s.db, id).worker, lease_a);

  const std::string ckpt = "job-" + std::to_string(id) + ".ckpt.h5", result = "job-" + std::to_string(id) + ".h5";
  r = s.put(id, ckpt, lease_a, hdf5_bytes(s.dir, "a.h5", 1.0));
  ASSERT_EQ(r.status, 201) << r.body;
  r = s.call("POST", "/api/jobs/" + std::to_string(id) + "/heartbeat", {{"lease", lease_a}, {"progress", 0.25}, {"checkpoint", ckpt}});
  ASSERT_EQ(r.status, 200) << r.body;
  const json doc_beat = json::parse(furrow::testing::doc_block("docs/api.md", "worker-heartbeat-example"));
  EXPECT_EQ(json::parse(r.body).size(), doc_beat.size()) << r.body;
  const auto before = job_in(s.db, id);
  EXPECT_EQ(before.checkpoint_path, s.results + "/" + ckpt);
  EXPECT_DOUBLE_EQ(before.progress, 0.25);

  // Bad uploads: 4xx, and the job and its checkpoint as they were.
  const std::string good = file_bytes(before.checkpoint_path);
  const std::string valid = hdf5_bytes(s.dir, "b.h5", 2.0);
  struct Bad {
    std::string what, name, lease, bytes;
    int status;
  };
  const std::vector<Bad> bad = {
      {"wrong lease", ckpt, std::string("A#0000000000000000"), valid, 409},
      {"not HDF5", ckpt, lease_a, std::string(4096, 'x'), 422},
      {"truncated HDF5", ckpt, lease_a, valid.substr(0, valid.size() / 2), 422},
      {"over the limit", ckpt, lease_a, valid + std::string(std::size_t(1) << 20, '\0'), 413},
      {"another job's file", "job-" + std::to_string(id + 1) + ".h5", lease_a, valid, 400},
  };
  for (const auto& b : bad) {
    r = s.put(id, b.name, b.lease, b.bytes);
    EXPECT_EQ(r.status, b.status) << b.what << ": " << r.body;
    const auto now = job_in(s.db, id);
    EXPECT_EQ(now.state, "running") << b.what;
    EXPECT_EQ(now.worker, lease_a) << b.what;
    EXPECT_EQ(now.checkpoint_path, before.checkpoint_path) << b.what;
    EXPECT_EQ(file_bytes(before.checkpoint_path), good) << b.what << " replaced the checkpoint";
  }

  // A's heartbeat goes stale; B takes the job back and is offered A's checkpoint.
  std::this_thread::sleep_for(1500ms);
  r = s.call("POST", "/api/jobs/claim", {{"worker", "B"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const json claim_b = json::parse(r.body);
  const std::string lease_b = claim_b["lease"];
  EXPECT_NE(lease_b, lease_a);
  EXPECT_EQ(claim_b["files"], json::array({ckpt}));
  EXPECT_EQ(claim_b["job"]["attempts"], 2);
  // A is fenced: no heartbeat, no upload, no completion.
  r = s.call("POST", "/api/jobs/" + std::to_string(id) + "/heartbeat", {{"lease", lease_a}, {"progress", 0.5}});
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_NE(r.body.find("taken back"), std::string::npos) << r.body;
  r = s.put(id, result, lease_a, result_bytes(s.dir, "late.h5", 3000.0));
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_FALSE(std::filesystem::exists(s.results + "/" + result)) << "a fenced upload was written";
  r = s.call("GET", "/api/jobs/" + std::to_string(id) + "/files/" + ckpt + "?lease=" + lease_b.substr(0, lease_b.find('#')) + "%23" +
                        lease_b.substr(lease_b.find('#') + 1));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, good) << "B downloads the checkpoint A uploaded";
  // B finishes.
  const std::string final_bytes = result_bytes(s.dir, "final.h5", 4000.0);
  ASSERT_EQ(s.put(id, result, lease_b, final_bytes).status, 201);
  r = s.call("POST", "/api/jobs/" + std::to_string(id) + "/complete", {{"lease", lease_a}, {"result", result}, {"summary", {{"x", 1}}}});
  EXPECT_EQ(r.status, 409) << "A completes a job it lost: " << r.body;
  r = s.call("POST", "/api/jobs/" + std::to_string(id) + "/complete", {{"lease", lease_b}, {"result", result}, {"summary", {{"steady_mean_n", 1234.5}}}});
  ASSERT_EQ(r.status, 200) << r.body;
  const auto done = job_in(s.db, id);
  EXPECT_EQ(done.state, "done");
  EXPECT_EQ(done.completions, 1);
  EXPECT_EQ(done.result_path, s.results + "/" + result);
  EXPECT_FALSE(std::filesystem::exists(s.results + "/" + ckpt)) << "the checkpoint outlived the result";
  // A's late result after the end: refused, the result untouched.
  r = s.put(id, result, lease_a, result_bytes(s.dir, "later.h5", 5000.0));
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_EQ(file_bytes(done.result_path), final_bytes);

  // A cancel reaches the holder at its next heartbeat; its fail makes the job cancelled.
  const auto id2 = furrow::testing::enqueue_pass(s.db, 260, 1.0);
  r = s.call("POST", "/api/jobs/claim", {{"worker", "C"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const std::string lease_c = json::parse(r.body)["lease"];
  ASSERT_EQ(s.call("POST", "/api/jobs/" + std::to_string(id2) + "/cancel").status, 200);
  r = s.call("POST", "/api/jobs/" + std::to_string(id2) + "/heartbeat", {{"lease", lease_c}, {"progress", 0.1}});
  EXPECT_EQ(r.status, 409);
  EXPECT_NE(r.body.find("cancelled"), std::string::npos) << r.body;
  ASSERT_EQ(s.call("POST", "/api/jobs/" + std::to_string(id2) + "/fail", {{"lease", lease_c}, {"error", "cancelled"}}).status, 200);
  EXPECT_EQ(job_in(s.db, id2).state, "cancelled");
  // A worker's folder may hold files of another daemon's job of the same number (or of an
  // attempt since taken back): the runner would read a finished replica back as the result.
  // A claim leaves there only what the daemon offers.
  const auto id3 = furrow::testing::enqueue_pass(s.db, 300, 1.0);
  const std::string local = s.dir.file("worker-folder");
  std::filesystem::create_directories(local);
  const std::string n3 = std::to_string(id3);
  for (const std::string f : {"job-" + n3 + ".h5", "job-" + n3 + "-r2.h5", "job-" + n3 + ".ckpt.h5", "job-" + n3 + "0.h5"})
    std::ofstream(local + "/" + f) << "stale";
  furrow::web::HttpJobSource source(s.ep, "E", local);
  const auto claimed = source.claim();
  ASSERT_TRUE(claimed);
  EXPECT_EQ(claimed->id, id3);
  EXPECT_FALSE(std::filesystem::exists(local + "/job-" + n3 + ".h5"));
  EXPECT_FALSE(std::filesystem::exists(local + "/job-" + n3 + "-r2.h5"));
  EXPECT_FALSE(std::filesystem::exists(local + "/job-" + n3 + ".ckpt.h5"));
  EXPECT_TRUE(std::filesystem::exists(local + "/job-" + n3 + "0.h5")) << "another job's file stays";
  EXPECT_TRUE(source.release(*claimed));
  // Nothing left for a claim now but job 3, released: and then nothing.
  ASSERT_EQ(s.call("POST", "/api/jobs/claim", {{"worker", "D"}}).status, 200);
  EXPECT_EQ(s.call("POST", "/api/jobs/claim", {{"worker", "D"}}).status, 204);
}

namespace {
std::vector<std::string> http_worker_args(const Daemonside& s, const std::string& results, std::vector<std::string> more) {
  std::vector<std::string> a = {"worker", "--url", s.daemon->url(), "--token-file", s.dir.file("token"), "--result-dir", results,
                                "--bed-cache", furrow::testing::bed_cache(), "--progress-every-s", "1"};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}
std::set<std::int64_t> started_in(const std::string& log) {
  std::set<std::int64_t> ids;
  std::istringstream in(log);
  const std::regex re(R"(^job (\d+) started: )");
  std::smatch m;
  for (std::string line; std::getline(in, line);)
    if (std::regex_search(line, m, re)) ids.insert(std::stoll(m[1]));
  return ids;
}
}  // namespace

TEST(HttpWorkers, TwoRacingOverTwentyShortJobsClaimNoneTwiceAndDoEachOnce) {
  Daemonside s(15, 64);
  std::set<std::int64_t> all;
  // Twenty passes of 2 cm on the test bed (the bed from the cache; each job takes a second or two).
  for (int k = 0; k < 20; ++k) all.insert(furrow::testing::enqueue_pass(s.db, 150 + 5 * k, 1.0, {{"travel_m", 0.02}}));
  ASSERT_EQ(all.size(), 20u);
  ChildProcess a(F, http_worker_args(s, s.dir.file("a"), {"--threads", "1", "--name", "A", "--once"}), s.dir.file("a.log"));
  ChildProcess b(F, http_worker_args(s, s.dir.file("b"), {"--threads", "1", "--name", "B", "--once"}), s.dir.file("b.log"));
  const auto sa = a.wait_exit(600s), sb = b.wait_exit(600s);
  ASSERT_TRUE(sa && sb) << slurp(s.dir.file("a.log")) << slurp(s.dir.file("b.log"));
  EXPECT_TRUE(WIFEXITED(*sa) && WEXITSTATUS(*sa) == 0) << slurp(s.dir.file("a.log"));
  EXPECT_TRUE(WIFEXITED(*sb) && WEXITSTATUS(*sb) == 0) << slurp(s.dir.file("b.log"));
  const auto by_a = started_in(slurp(s.dir.file("a.log"))), by_b = started_in(slurp(s.dir.file("b.log")));
  EXPECT_FALSE(by_a.empty());
  EXPECT_FALSE(by_b.empty());
  std::set<std::int64_t> seen = by_a;
  for (auto id : by_b) EXPECT_TRUE(seen.insert(id).second) << "job " << id << " started by both workers";
  EXPECT_EQ(seen, all);
  for (auto id : all) {
    const auto j = job_in(s.db, id);
    EXPECT_EQ(j.state, "done") << "job " << id << ": " << j.error;
    EXPECT_EQ(j.completions, 1) << "job " << id;
    EXPECT_EQ(j.attempts, 1) << "job " << id << " was claimed more than once";
    // The result is the daemon's, in its folder, and a real pass result.
    EXPECT_EQ(j.result_path, s.results + "/job-" + std::to_string(id) + ".h5");
    EXPECT_TRUE(std::filesystem::is_regular_file(j.result_path)) << j.result_path;
    EXPECT_TRUE(j.summary.contains("steady_mean_n")) << j.summary.dump();
  }
}

TEST(HttpWorkers, KillNineMidJobThenAnotherWorkerElsewhereFinishesItOnceFromTheUploadedCheckpoint) {
  Daemonside s(3, 64);
  // The test preset's short pass (FURROW_PRESET_DIR) slowly: long enough to be killed mid-way.
  const auto id = furrow::testing::enqueue_pass(s.db, 220, 0.25);
  furrow::jobs::Job at_kill;
  {
    ChildProcess a(F, http_worker_args(s, s.dir.file("a"), {"--threads", "1", "--name", "A", "--checkpoint-every-s", "0.5"}),
                   s.dir.file("a.log"));
    ASSERT_TRUE(wait_for([&] {
      const auto j = job_in(s.db, id);
      return j.state != "queued" && (j.state != "running" || (!j.checkpoint_path.empty() && j.progress > 0.3));
    }, 600s, 20ms)) << slurp(s.dir.file("a.log"));
    ASSERT_EQ(job_in(s.db, id).state, "running") << "the job ended before it could be killed: " << slurp(s.dir.file("a.log"));
    const int status = a.stop(SIGKILL);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    at_kill = job_in(s.db, id);
  }
  // The checkpoint is the daemon's copy, not A's file.
  EXPECT_EQ(at_kill.checkpoint_path, s.results + "/job-" + std::to_string(id) + ".ckpt.h5");
  ASSERT_TRUE(std::filesystem::is_regular_file(at_kill.checkpoint_path));
  std::filesystem::remove_all(s.dir.file("a"));  // B cannot read A's disk
  ChildProcess b(F, http_worker_args(s, s.dir.file("b"), {"--threads", "2", "--name", "B"}), s.dir.file("b.log"));
  ASSERT_TRUE(wait_for([&] { return job_in(s.db, id).state == "done"; }, 300s)) << slurp(s.dir.file("b.log"));
  b.stop(SIGTERM);
  const auto done = job_in(s.db, id);
  EXPECT_EQ(done.completions, 1);
  EXPECT_EQ(done.attempts, 2);
  EXPECT_EQ(done.worker.substr(0, 2), "B#");
  EXPECT_EQ(done.summary["resumed"], true) << "B went on from A's checkpoint: " << done.summary.dump();
  EXPECT_EQ(done.result_path, s.results + "/job-" + std::to_string(id) + ".h5");
  EXPECT_TRUE(std::filesystem::is_regular_file(done.result_path));
}
