// What a worker, a file or a crowd can do to the daemon (issue 35): result files that read
// other files or declare huge arrays, bodies sent before the token or lease is known, a
// completion without its replicas, tokens on command lines or in links, and more clients than
// the daemon has file descriptors. Real daemon, real sockets on loopback, real HDF5 files.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <nlohmann/json.hpp>

#include "daemon/daemon_helpers.hpp"
#include "furrow/common/secret.hpp"
#include "furrow/common/text.hpp"
#include "furrow/jobs/job_queue.hpp"
#include "furrow/sim_result/result_check.hpp"
#include "furrow/h5/h5.hpp"
#include "support/pass_files.hpp"
#include "support/run_command.hpp"

using namespace furrow;
using namespace furrow::testing;
using namespace furrow::testing::daemon_helpers;
using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const std::string kToken = "hostile-results-token";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::int64_t enqueue(const std::string& db, double depth, int replicas = 1) {
  store::RunStore st(db);
  jobs::SimParams p;
  p.depth_setpoint_mm = depth;
  p.speed_setpoint_mps = 1.0;
  p.preset = "test";
  p.replicas = replicas;
  return jobs::JobQueue(st.db()).enqueue(p).first;
}

// The daemon with a token, no worker of its own, and its results in dir/results.
struct Served {
  TempDir dir;
  std::string db = dir.file("d.db"), results = dir.file("results");
  std::unique_ptr<Daemon> daemon;
  web::Endpoint ep;
  explicit Served(int max_open_files = 0, json http = json::object()) {
    { store::RunStore st(db); }
    std::ofstream(dir.file("token")) << kToken << "\n";
    http["port"] = 0;
    if (!http.contains("token_file")) http["token"] = kToken;
    std::ofstream(dir.file("serve.json")) << json{{"database", db}, {"journal_dir", dir.file("journal")}, {"result_dir", results},
                                                  {"http", http}}
                                                 .dump();
    daemon = std::make_unique<Daemon>(F, std::vector<std::string>{"--config", dir.file("serve.json"), "--no-worker",
                                                                  "--soil-calibration", "off"},
                                      dir.file("serve.log"), max_open_files);
    ep = daemon->endpoint();
    ep.token = kToken;
  }
  web::ClientResponse call(const std::string& method, const std::string& target, const json& body = nullptr) const {
    return web::http_request(ep, method, target, body.is_null() ? "" : body.dump());
  }
  // Claims job `id` as `worker`; returns the lease.
  std::string claim(std::int64_t id, const std::string& worker = "A") const {
    const auto r = call("POST", "/api/jobs/claim", {{"worker", worker}, {"job", id}});
    EXPECT_EQ(r.status, 200) << r.body;
    return json::parse(r.body).value("lease", "");
  }
  web::ClientResponse put(std::int64_t id, const std::string& name, const std::string& lease, const std::string& bytes) const {
    return web::http_request(ep, "PUT", "/api/jobs/" + std::to_string(id) + "/files/" + name + "?lease=" + percent_encoded(lease),
                             bytes, std::chrono::seconds(30), "application/x-hdf5");
  }
};

// What the daemon answers to a request of which only the header is sent: the status line, or
// "" if nothing came within `wait` (it is waiting for the body).
std::string answer_to_header_alone(const web::Endpoint& ep, const std::string& head, std::chrono::milliseconds wait) {
  boost::asio::io_context io;
  boost::asio::ip::tcp::socket sock(io);
  sock.connect({boost::asio::ip::make_address(ep.host), ep.port});
  boost::asio::write(sock, boost::asio::buffer(head));
  sock.non_blocking(true);
  std::string got;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < deadline && got.find("\r\n") == std::string::npos) {
    char buf[512];
    boost::system::error_code ec;
    const auto n = sock.read_some(boost::asio::buffer(buf), ec);
    if (n) got.append(buf, n);
    else if (ec && ec != boost::asio::error::would_block) break;
    else std::this_thread::sleep_for(10ms);
  }
  return got.substr(0, got.find("\r\n"));
}

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream rest(all.substr(all.rfind(')') + 2));
  std::string field;
  long utime = 0, stime = 0;
  for (int k = 3; k <= 15 && rest >> field; ++k) {
    if (k == 14) utime = std::atol(field.c_str());
    if (k == 15) stime = std::atol(field.c_str());
  }
  return double(utime + stime) / double(sysconf(_SC_CLK_TCK));
}

}  // namespace

// The HDF5 layer, wherever it is called: nothing a file declares makes it read another file,
// block on a FIFO, allocate past the budget or write past one value.
TEST(HostileResultFiles, TheReaderRefusesExternalStorageLinksFifosAndDeclaredSizes) {
  TempDir dir;
  const std::string secret = dir.file("secret.bin");
  {
    std::ofstream out(secret, std::ios::binary);
    const std::vector<double> v(700, 31337.0);
    out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(double)));
  }
  const std::string ext = dir.file("external.h5");
  write_result_with_external_draft(ext, secret);
  for (const auto& read : std::vector<std::function<void()>>{
           [&] { h5::File f(ext, h5::File::Mode::read_only); },
           [&] { simlink::PassResult::read(ext); },
           [&] { simlink::check_pass_result(ext); }}) {
    const std::string e = error_of(read);
    EXPECT_NE(e.find("external storage"), std::string::npos) << e;
    EXPECT_NE(e.find("draft_n"), std::string::npos) << "names the dataset: " << e;
  }
  // A FIFO as the outside file, or as the result itself, must not block the reader.
  const std::string fifo = dir.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string ext_fifo = dir.file("external-fifo.h5");
  write_result_with_external_draft(ext_fifo, fifo);
  EXPECT_NE(error_of([&] { simlink::PassResult::read(ext_fifo); }).find("external storage"), std::string::npos);
  EXPECT_NE(error_of([&] { simlink::PassResult::read(fifo); }).find("not a regular file"), std::string::npos);
  // Soft and external links.
  const std::string soft = dir.file("soft.h5"), elink = dir.file("elink.h5"), plain = dir.file("plain.h5");
  valid_pass_result(220, 1, 4000).write(plain);
  write_result_with_link(soft, false);
  write_result_with_link(elink, true, plain);
  EXPECT_NE(error_of([&] { simlink::PassResult::read(soft); }).find("soft link"), std::string::npos);
  EXPECT_NE(error_of([&] { simlink::PassResult::read(elink); }).find("external link"), std::string::npos);
  // 4.5 KB that declare 6 x 2^25 doubles (1.5 GiB): refused on the declaration, under a budget.
  const std::string big = dir.file("big.h5");
  write_result_declaring(big, hsize_t(1) << 25);
  EXPECT_LT(fs::file_size(big), 100000u);
  ::setenv("FURROW_MEMORY_LIMIT", "512M", 1);
  const std::string e = error_of([&] { simlink::PassResult::read(big); });
  ::unsetenv("FURROW_MEMORY_LIMIT");
  EXPECT_NE(e.find("declares"), std::string::npos) << e;
  // Without a budget that small, the result check still knows the pass it claims to be.
  const std::string e2 = error_of([&] { simlink::check_pass_result(big); });
  EXPECT_NE(e2.find("records at most"), std::string::npos) << e2;
  // An attribute of many values read as one value: refused, not written past the one.
  const std::string many = dir.file("many.h5");
  valid_pass_result(220, 1, 4000).write(many);
  {
    const hid_t f = H5Fopen(many.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Adelete(f, "steady_mean_n");
    const hsize_t n = 1000;  // 8 KB: an attribute in the object header (64 KB at most there)
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate2(f, "steady_mean_n", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Aclose(a);
    H5Sclose(sp);
    H5Fclose(f);
  }
  const std::string e3 = error_of([&] { simlink::PassResult::read(many); });
  EXPECT_NE(e3.find("more than one value"), std::string::npos) << e3;
}

// The result check: a valid result passes; one whose figures are not its curve's, or that is
// another pass's, does not.
TEST(HostileResultFiles, AResultIsBelievedOnlyWhenItsFiguresAreItsOwnCurves) {
  TempDir dir;
  const std::string ok = dir.file("ok.h5");
  valid_pass_result(220, 1.0, 4000).write(ok);
  EXPECT_NO_THROW(simlink::check_pass_result(ok, {220.0, 1.0}));
  EXPECT_NE(error_of([&] { simlink::check_pass_result(ok, {260.0, 1.0}); }).find("the job's is at 260"), std::string::npos);
  auto forged = valid_pass_result(220, 1.0, 4000);
  forged.steady_mean_n = 6500;
  forged.write(dir.file("forged.h5"));
  EXPECT_NE(error_of([&] { simlink::check_pass_result(dir.file("forged.h5")); }).find("own curve gives"), std::string::npos);
  auto nan = valid_pass_result(220, 1.0, 4000);
  nan.draft_n[100] = std::nan("");
  nan.write(dir.file("nan.h5"));
  EXPECT_NE(error_of([&] { simlink::check_pass_result(dir.file("nan.h5")); }).find("not finite at record 100"), std::string::npos);
  {
    h5::File f(dir.file("empty.h5"), h5::File::Mode::create_truncate);
  }
  EXPECT_NE(error_of([&] { simlink::check_pass_result(dir.file("empty.h5")); }).find("'format' is missing"), std::string::npos);
}

TEST(HostileResultUploads, TheDaemonStoresOnlyValidResultsAndCompletesOnlyWithEveryReplica) {
  Served s;
  const auto id = enqueue(s.db, 220, 2);
  const std::string lease = s.claim(id);
  const std::string n = std::to_string(id), r1 = "job-" + n + ".h5", r2 = "job-" + n + "-r2.h5";
  // A file the daemon would read another file through, one that declares 1.5 GiB, an empty
  // HDF5 file: 422, naming what was wrong, and nothing stored.
  std::ofstream(s.dir.file("secret.bin")) << std::string(5600, 'S');
  write_result_with_external_draft(s.dir.file("ext.h5"), s.dir.file("secret.bin"));
  write_result_declaring(s.dir.file("big.h5"), hsize_t(1) << 25);
  { h5::File f(s.dir.file("empty.h5"), h5::File::Mode::create_truncate); }
  for (const auto& [file, says] : std::vector<std::pair<std::string, std::string>>{
           {"ext.h5", "external storage"}, {"big.h5", "records at most"}, {"empty.h5", "'format' is missing"}}) {
    const auto r = s.put(id, r1, lease, file_bytes(s.dir.file(file)));
    EXPECT_EQ(r.status, 422) << file << ": " << r.body;
    EXPECT_NE(r.body.find(says), std::string::npos) << file << ": " << r.body;
    EXPECT_NE(r.body.find(r1), std::string::npos) << "names the upload: " << r.body;
    EXPECT_FALSE(fs::exists(s.results + "/" + r1)) << file << " was stored";
  }
  // A file on which HDF5 1.10 reads past its heap (found by libFuzzer; under ASan it aborts):
  // checked in a child process, so whatever the library does there, the daemon answers 422 and
  // logs on.
  {
    const auto r = s.put(id, r1, lease, file_bytes(std::string(FURROW_SOURCE_DIR) + "/tests/daemon/data/hdf5-attribute-overflow.h5"));
    EXPECT_EQ(r.status, 422) << r.body;
    EXPECT_FALSE(fs::exists(s.results + "/" + r1));
    EXPECT_EQ(s.call("GET", "/api/status").status, 200);
  }
  // A replica the job does not have is not a file of it.
  EXPECT_EQ(s.put(id, "job-" + n + "-r3.h5", lease, file_bytes(s.dir.file("ext.h5"))).status, 400);
  // The first replica alone: complete is 422 naming the missing one.
  valid_pass_result(220, 1.0, 4000).write(s.dir.file("a.h5"));
  valid_pass_result(220, 1.0, 5000).write(s.dir.file("b.h5"));
  ASSERT_EQ(s.put(id, r1, lease, file_bytes(s.dir.file("a.h5"))).status, 201);
  auto r = s.call("POST", "/api/jobs/" + n + "/complete",
                  {{"lease", lease}, {"result", r1}, {"summary", {{"steady_mean_n", 6500}, {"replica_mean_n", 6500}}}});
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_NE(r.body.find(r2), std::string::npos) << r.body;
  {
    store::RunStore st(s.db);
    EXPECT_EQ(jobs::JobQueue(st.db()).get(id)->state, jobs::JobState::running);
  }
  // Both: done, and the figures are the files', not the 6500 the worker posted.
  ASSERT_EQ(s.put(id, r2, lease, file_bytes(s.dir.file("b.h5"))).status, 201);
  r = s.call("POST", "/api/jobs/" + n + "/complete",
             {{"lease", lease}, {"result", r1}, {"summary", {{"steady_mean_n", 6500}, {"replica_mean_n", 6500}}}});
  ASSERT_EQ(r.status, 200) << r.body;
  const auto done = json::parse(r.body);
  const double m1 = simlink::PassResult::read(s.dir.file("a.h5")).steady_mean_n;
  const double m2 = simlink::PassResult::read(s.dir.file("b.h5")).steady_mean_n;
  EXPECT_DOUBLE_EQ(done["summary"]["replica_mean_n"].get<double>(), (m1 + m2) / 2);
  EXPECT_DOUBLE_EQ(done["summary"]["steady_mean_n"].get<double>(), m1);
  EXPECT_EQ(done["summary"]["replicas"].size(), 2u);
  EXPECT_EQ(done["worker"], "A") << "the lease is not shown";
  // The summary the report shows is the files' too.
  const auto summary = json::parse(s.call("GET", "/api/summary").body);
  EXPECT_EQ(summary.dump().find("6500"), std::string::npos) << summary.dump();
}

// `furrow check-result`, the check the daemon runs in a child on every upload.
TEST(HostileResultUploads, CheckResultPassesARealResultAndNamesWhatIsWrongWithOthers) {
  TempDir dir;
  valid_pass_result(220, 1.0, 4000).write(dir.file("ok.h5"));
  write_result_with_external_draft(dir.file("ext.h5"), dir.file("ok.h5"));
  auto r = run_command(F + " check-result " + dir.file("ok.h5") + " --depth-mm 220 --speed-mps 1", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(json::parse(r.out)["valid"].get<bool>()) << r.out;
  r = run_command(F + " check-result " + dir.file("ok.h5") + " --depth-mm 260", dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("the job's is at 260"), std::string::npos) << r.err;
  r = run_command(F + " check-result " + dir.file("ext.h5"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("external storage"), std::string::npos) << r.err;
}

TEST(HostileResultUploads, TheTokenAndTheLeaseAreCheckedBeforeABodyIsRead) {
  Served s;
  const auto id = enqueue(s.db, 220);
  const std::string lease = s.claim(id);
  const std::string target = "/api/jobs/" + std::to_string(id) + "/files/job-" + std::to_string(id) + ".h5";
  const long before = rss_kib(s.daemon->pid());
  // 500 MB announced each time; the body never sent. The answer comes on the header.
  const std::string big = "Content-Type: application/x-hdf5\r\nContent-Length: 500000000\r\n\r\n";
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(answer_to_header_alone(s.ep, "PUT " + target + "?lease=" + percent_encoded(lease) + " HTTP/1.1\r\nHost: x\r\n" + big, 3000ms),
              "HTTP/1.1 401 Unauthorized")
        << "no token";
    EXPECT_EQ(answer_to_header_alone(s.ep, "PUT " + target + "?lease=A%23f00 HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                                               kToken + "\r\n" + big,
                                     3000ms),
              "HTTP/1.1 409 Conflict")
        << "a token, a wrong lease";
  }
  const long after = rss_kib(s.daemon->pid());
  EXPECT_LT(after - before, 50 * 1024) << "KiB held after eight refused uploads";
  // The right token and lease: the daemon waits for the body (no answer yet).
  EXPECT_EQ(answer_to_header_alone(s.ep, "PUT " + target + "?lease=" + percent_encoded(lease) + " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                                             kToken + "\r\n" + big,
                                   500ms),
            "");
  EXPECT_EQ(s.call("GET", "/api/status").status, 200);
}

TEST(HostileResultUploads, LeasesAreTheHoldersAloneAndRoutesAnswerAsTheyShould) {
  Served s;
  const auto id = enqueue(s.db, 220);
  const std::string lease = s.claim(id, "A");
  ASSERT_NE(lease.find('#'), std::string::npos);
  // Nobody else sees the lease.
  for (const std::string& target : std::vector<std::string>{"/api/jobs", "/api/jobs/" + std::to_string(id), "/api/depths/220"}) {
    const auto r = s.call("GET", target);
    EXPECT_EQ(r.body.find(lease.substr(lease.find('#') + 1)), std::string::npos) << target << ": " << r.body;
  }
  // A made-up lease is not said to be "taken back by another worker".
  auto r = s.call("POST", "/api/jobs/" + std::to_string(id) + "/heartbeat", {{"lease", "A#0123456789abcdef"}, {"progress", 0.5}});
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.body.find("taken back by another worker"), std::string::npos) << r.body;
  EXPECT_NE(r.body.find("another lease"), std::string::npos) << r.body;
  // GET on the claim route is the wrong method, not a bad job id.
  EXPECT_EQ(s.call("GET", "/api/jobs/claim").status, 405);
}

TEST(HostileTokens, TheTokenIsNeverOnACommandLineNorInAPageLink) {
  TempDir dir;
  // On the daemon's and the clients' command lines: refused, naming what to use.
  for (const std::string args : {"serve --db " + dir.file("d.db") + " --token sesame-sesame-sesame", std::string("run --token sesame status"),
                                  std::string("tail --token sesame")}) {
    const auto r = run_command("timeout 10 " + F + " " + args, dir);  // a daemon that took the token would run on
    EXPECT_EQ(r.status, 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("--token-file"), std::string::npos) << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir.file("d.db"))) << "the refused daemon opened its database";
  // A bad address is an error naming the field, not an internal error.
  const auto bad = run_command("timeout 10 " + F + " serve --db " + dir.file("d.db") + " --address 127.0.0.1x", dir);
  EXPECT_EQ(bad.status, 1) << bad.err;
  EXPECT_NE(bad.err.find("http.address"), std::string::npos) << bad.err;
  // A browser's first visit with ?token=: a cookie, and the page again without it; links plain.
  // (The token from http.token_file this time.)
  std::ofstream(dir.file("token")) << kToken << "\n";
  Served s(0, {{"token_file", dir.file("token")}});
  auto anonymous = s.ep;
  anonymous.token.reset();
  auto r = web::http_request(anonymous, "GET", "/report/runs?token=" + kToken);
  EXPECT_EQ(r.status, 303) << r.body;
  EXPECT_EQ(r.headers["location"], "/report/runs");
  const std::string cookie = r.headers["set-cookie"];
  EXPECT_EQ(cookie.rfind("furrow_token=" + percent_encoded(kToken) + ";", 0), 0u) << cookie;
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
  r = web::http_request(anonymous, "GET", "/report/runs", "", std::chrono::seconds(10), "", {{"Cookie", "furrow_token=" + kToken}});
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body.find("token"), std::string::npos) << "a page mentions the token";
  EXPECT_EQ(web::http_request(anonymous, "GET", "/report/runs", "", std::chrono::seconds(10), "", {{"Cookie", "furrow_token=wrong"}}).status,
            401);
  // Same-length wrong tokens are refused like any other.
  EXPECT_FALSE(equal_in_constant_time(kToken, std::string(kToken.size(), 'x')));
  EXPECT_TRUE(equal_in_constant_time(kToken, kToken));
  EXPECT_FALSE(equal_in_constant_time(kToken, kToken + "x"));
}

// 150 live streams under `ulimit -n 128`: the streams over the cap are refused, accept never
// spins, and the API answers throughout.
TEST(HostileCrowd, MoreClientsThanDescriptorsLeaveTheApiReachableAndTheCpuIdle) {
  Served s(128);
  boost::asio::io_context io;
  std::vector<std::unique_ptr<boost::asio::ip::tcp::socket>> clients;
  const std::string req = "GET /api/live HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + kToken + "\r\n\r\n";
  for (int k = 0; k < 150; ++k) {
    auto sock = std::make_unique<boost::asio::ip::tcp::socket>(io);
    boost::system::error_code ec;
    sock->connect({boost::asio::ip::make_address(s.ep.host), s.ep.port}, ec);
    if (ec) continue;
    boost::asio::write(*sock, boost::asio::buffer(req), ec);
    clients.push_back(std::move(sock));
  }
  std::this_thread::sleep_for(1s);
  const double cpu0 = cpu_seconds(s.daemon->pid());
  std::this_thread::sleep_for(2s);
  const double cpu = cpu_seconds(s.daemon->pid()) - cpu0;
  EXPECT_LT(cpu, 0.5) << "CPU seconds in 2 s with 150 clients (a spinning accept takes ~2)";
  const auto r = s.call("GET", "/api/status");
  ASSERT_EQ(r.status, 200) << "the API is reachable with " << clients.size() << " clients connected";
  const auto st = json::parse(r.body);
  ASSERT_TRUE(st.contains("http")) << st.dump();
  EXPECT_LT(st["http"]["max_connections"].get<std::size_t>(), 128u);
  EXPECT_EQ(st["http"]["event_streams"], st["http"]["max_event_streams"]) << st.dump();
  EXPECT_GT(st["http"]["refused_event_streams"].get<std::uint64_t>() + st["http"]["refused_connections"].get<std::uint64_t>(), 0u);
  clients.clear();
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(json::parse(s.call("GET", "/api/status").body)["http"]["event_streams"], 0);
}
