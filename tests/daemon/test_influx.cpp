// The InfluxDB output. Against a real server: Debian 12 packages InfluxDB 1.6, which has the
// v1 write API only, so the v1 path runs end to end into it (started here on free loopback
// ports, queried back). The v2 API (/api/v2/write, org, bucket, token) has no packaged server:
// it is checked by a recording HTTP server on loopback that refuses the first posts (503), so
// the retry is seen to lose and repeat nothing. Issue 40: a 1.6 with auth on, a user made by
// the test, the right password writes (with the static tags, the run's repeat and name, the
// link state as a field) and a wrong one is named as refused credentials.
#include <signal.h>
#include <sys/wait.h>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <atomic>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "daemon_helpers.hpp"
#include "furrow/common/text.hpp"
#include "support/run_command.hpp"
#include "furrow/common/utc_time.hpp"
#include "furrow/outputs/influx_sink.hpp"

namespace furrow::testing {
namespace {

using namespace daemon_helpers;
namespace http = boost::beast::http;

// influxd -config CONF with its HTTP API on 127.0.0.1:PORT and its data in the test's folder;
// with `auth`, [http] auth-enabled and an admin made by the first query (1.x takes one
// CREATE USER ... WITH ALL PRIVILEGES while no user exists), whom query() then signs in as.
struct InfluxServer {
  unsigned short port = 0, rpc_port = 0;
  pid_t pid = -1;
  web::Endpoint ep;
  std::string sign_in;  // "&u=admin&p=..." once there is an admin
  explicit InfluxServer(const TempDir& dir, bool auth = false) {
    // A free port is found by binding port 0 and closing it, so a test running beside this one
    // can take it before influxd binds it: then influxd exits, or another server answers. Either
    // way the start is tried again on new ports (three times), never reported as a failure of
    // the output under test.
    for (int attempt = 0; attempt < 3; ++attempt)
      if (start(dir, auth, attempt)) return;
    throw std::runtime_error("influxd did not start on three pairs of free ports (is the influxdb package installed?)");
  }
  bool start(const TempDir& dir, bool auth, int attempt) {
    port = free_tcp_port();
    rpc_port = free_tcp_port();
    const std::string conf = dir.file("influxdb-" + std::to_string(attempt) + ".conf");
    const std::string data = dir.file("influx-" + std::to_string(attempt));
    std::ofstream(conf) << "reporting-disabled = true\nbind-address = \"127.0.0.1:" << rpc_port << "\"\n"
                        << "[meta]\n  dir = \"" << data << "/meta\"\n"
                        << "[data]\n  dir = \"" << data << "/data\"\n  wal-dir = \"" << data
                        << "/wal\"\n  query-log-enabled = false\n"
                        << "[http]\n  bind-address = \"127.0.0.1:" << port << "\"\n  log-enabled = false\n"
                        << "  auth-enabled = " << (auth ? "true" : "false") << "\n"
                        << "[monitor]\n  store-enabled = false\n[continuous_queries]\n  enabled = false\n";
    pid = fork();
    if (pid == 0) {
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 1);
      dup2(null, 2);
      execlp("influxd", "influxd", "-config", conf.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    ep.host = "127.0.0.1";
    ep.port = port;
    for (int i = 0; i < 200; ++i) {  // up to 10 s for it to answer /ping
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        if (WIFEXITED(status) && WEXITSTATUS(status) == 127) throw std::runtime_error("influxd is not installed");
        return false;  // it could not bind (a port taken meanwhile): try new ports
      }
      try {
        const auto r = web::http_request(ep, "GET", "/ping");
        // influxd's own answer, not another test's server that took the port.
        if (r.status == 204 && r.headers.count("x-influxdb-version")) {
          if (auth) {
            query("CREATE USER admin WITH PASSWORD 'admin pass' WITH ALL PRIVILEGES", "POST");
            sign_in = "&u=admin&p=" + percent_encoded("admin pass");
          }
          return true;
        }
      } catch (const Error&) {
      }
      std::this_thread::sleep_for(50ms);
    }
    stop();
    return false;
  }
  void stop() {
    if (pid <= 0) return;
    kill(pid, SIGTERM);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~InfluxServer() { stop(); }
  // InfluxQL; the series' values, times in microseconds.
  json query(const std::string& q, const std::string& method = "GET") const {
    const auto r = web::http_request(ep, method, "/query?db=furrow&epoch=u&q=" + percent_encoded(q) + sign_in);
    EXPECT_EQ(r.status, 200) << q << ": " << r.body;
    return json::parse(r.body)["results"][0];
  }
};

// Columns by name of a query's single series: rows of {column: value}.
std::vector<std::map<std::string, json>> rows(const json& result) {
  std::vector<std::map<std::string, json>> out;
  if (!result.contains("series")) return out;
  const json series = result["series"][0];
  for (const auto& v : series["values"]) {
    std::map<std::string, json> row;
    for (std::size_t c = 0; c < series["columns"].size(); ++c) row[series["columns"][c]] = v[c];
    out.push_back(row);
  }
  return out;
}

json wait_written(const Daemon& d, std::size_t lines, std::chrono::seconds timeout = 15s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  json st;
  while (std::chrono::steady_clock::now() < deadline) {
    st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["influxdb"];
    if (st["written"].get<std::size_t>() >= lines && st["queued"] == 0) break;
    std::this_thread::sleep_for(100ms);
  }
  return st;
}

TEST(InfluxOutput, EverySampleAndTheRunEventsReachARealInfluxDb) {
  TempDir dir;
  InfluxServer influx(dir);
  influx.query("CREATE DATABASE furrow", "POST");
  const auto udp = free_udp_port();
  Daemon d(F,
           args_with_config(dir, udp, {{"influxdb", {{"url", "http://127.0.0.1:" + std::to_string(influx.port)}, {"api", "v1"},
                                                     {"db", "furrow"}}}}),
           dir.file("serve.log"));
  const auto [id, stored] = log_a_run(d, udp, dir);
  ASSERT_GT(stored, 100u);
  const auto status = wait_written(d, stored + 2);  // the samples and the two run events at least
  EXPECT_EQ(status["connected"], true) << status.dump();
  EXPECT_EQ(status["rejected"], 0) << status.dump();
  EXPECT_EQ(status["dropped"], 0) << status.dump();

  store::RunStore st(dir.file("f.db"));
  const auto run = *st.get_run(id);
  const auto samples = st.samples(id);
  const std::int64_t started_us = utc_iso8601_to_unix_us(run.started_at);
  // Every sample once, at the run's start plus its run time, with the stored draft.
  const auto points = rows(influx.query("SELECT seq, t_s, draft_n, top_link_n FROM furrow_sample WHERE run = '" +
                                        std::to_string(id) + "' ORDER BY time"));
  ASSERT_EQ(points.size(), samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_EQ(points[k].at("seq").get<std::uint64_t>(), samples[k].seq) << k;
    EXPECT_EQ(points[k].at("time").get<std::int64_t>(), started_us + std::llround(samples[k].t_s * 1e6)) << k;
    EXPECT_NEAR(points[k].at("draft_n").get<double>(), samples[k].draft_n, 1e-6 * std::abs(samples[k].draft_n) + 1e-6) << k;
    EXPECT_NEAR(points[k].at("top_link_n").get<double>(), samples[k].force_n[0], 1e-6 * std::abs(samples[k].force_n[0]) + 1e-6);
  }
  // The run's events, with what the store says of it.
  const auto events = rows(influx.query("SELECT * FROM furrow_event WHERE run = '" + std::to_string(id) + "' ORDER BY time"));
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].at("kind"), "run_started");
  EXPECT_EQ(events[0].at("time").get<std::int64_t>(), started_us);
  EXPECT_EQ(events[0].at("depth_mm").get<double>(), 220.0);
  EXPECT_EQ(events[1].at("kind"), "run_stopped");
  EXPECT_EQ(events[1].at("samples").get<std::size_t>(), stored);
  EXPECT_NEAR(events[1].at("mean_draft_n").get<double>(), *run.summary.mean_draft_n, 1e-6 * *run.summary.mean_draft_n);
  // The decode counters, once a second: within a few ticks of the stop they count every frame.
  std::uint64_t good_frames = 0;
  for (int i = 0; i < 50 && good_frames < stored; ++i) {
    std::this_thread::sleep_for(100ms);
    const auto decode = rows(influx.query("SELECT last(good_frames) FROM furrow_decode"));
    ASSERT_EQ(decode.size(), 1u);
    good_frames = decode[0].at("last").get<std::uint64_t>();
  }
  EXPECT_GE(good_frames, stored);
}

// The sink's status once last_error says something (or after 5 s).
json status_once_failed(const Daemon& d) {
  json st;
  for (const auto deadline = std::chrono::steady_clock::now() + 5s; std::chrono::steady_clock::now() < deadline;
       std::this_thread::sleep_for(50ms)) {
    st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["influxdb"];
    if (st["last_error"].is_string()) break;
  }
  return st;
}

// InfluxDB 1.6 with auth on and a user with WRITE on the database, two daemons at once: the
// right one (password_file) writes every sample with the static tags and the run's repeat and
// name as tags, the events with the static tags, the decode counters with the link state as a
// field; the wrong one (its password from $CREDENTIALS_DIRECTORY/influx-password) is refused,
// says so in /api/status and on stderr, and its database has every sample; a third, whose
// user may only read, is refused with 403.
TEST(InfluxOutput, WithAuthOnTheRightPasswordWritesTaggedLinesAndAWrongOneIsNamed) {
  TempDir dir, wrong_dir;
  InfluxServer influx(dir, true);
  influx.query("CREATE DATABASE furrow", "POST");
  influx.query("CREATE USER logger WITH PASSWORD 'furrow, pass'", "POST");
  influx.query("GRANT WRITE ON furrow TO logger", "POST");
  influx.query("CREATE USER viewer WITH PASSWORD 'viewer pass'", "POST");
  influx.query("GRANT READ ON furrow TO viewer", "POST");
  std::ofstream(dir.file("influx.password")) << "furrow, pass\n";
  std::filesystem::create_directories(wrong_dir.file("credentials"));
  std::ofstream(wrong_dir.file("credentials/influx-password")) << "furrow pass\n";
  const json tags = {{"site", "north field"}, {"tractor", "JD6155"}};
  json section = {{"url", "http://127.0.0.1:" + std::to_string(influx.port)}, {"api", "v1"}, {"db", "furrow"},
                  {"username", "logger"}, {"tags", tags}};
  const auto udp = free_udp_port(), wrong_udp = free_udp_port();
  std::unique_ptr<Daemon> wrong;
  {
    const ScopedEnv creds("CREDENTIALS_DIRECTORY", wrong_dir.file("credentials"));
    wrong = std::make_unique<Daemon>(F, args_with_config(wrong_dir, wrong_udp, {{"influxdb", section}}), wrong_dir.file("serve.log"));
  }
  section["password_file"] = dir.file("influx.password");
  Daemon d(F, args_with_config(dir, udp, {{"influxdb", section}}), dir.file("serve.log"));
  // A user who may read but not write: 403, named too (its decode counters are posted without a run).
  TempDir viewer_dir;
  std::ofstream(viewer_dir.file("influx.password")) << "viewer pass\n";
  json viewer_section = section;
  viewer_section["username"] = "viewer";
  viewer_section["password_file"] = viewer_dir.file("influx.password");
  Daemon viewer(F, args_with_config(viewer_dir, free_udp_port(), {{"influxdb", viewer_section}}), viewer_dir.file("serve.log"));
  std::pair<std::int64_t, std::size_t> wrong_run;
  std::size_t wrong_delivered = 0, delivered = 0;
  // 1.5 s runs, at once, with a tare window of 0.5 s (the built-in 2 s would hold every sample back to the stop).
  std::thread other([&] { wrong_run = log_a_run(*wrong, wrong_udp, wrong_dir, 1.5, {{"tare_window_s", 0.5}}, &wrong_delivered); });
  const auto [id, stored] = log_a_run(d, udp, dir, 1.5, {{"name", "deep, wet=1"}, {"repeat", 2}, {"tare_window_s", 0.5}}, &delivered);
  other.join();
  EXPECT_EQ(stored, delivered);

  const auto st = wait_written(d, stored + 2);
  EXPECT_EQ(st["auth"], "basic") << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << st.dump();
  EXPECT_EQ(st.dump().find("pass"), std::string::npos) << "the password shows in /api/status";
  // Every sample found by its run, repeat, name and static tags.
  const auto counted = rows(influx.query("SELECT count(draft_n) FROM furrow_sample WHERE run = '" + std::to_string(id) +
                                         "' AND \"repeat\" = '2' AND \"name\" = 'deep, wet=1' AND site = 'north field' AND "
                                         "tractor = 'JD6155'"));
  ASSERT_EQ(counted.size(), 1u);
  EXPECT_EQ(counted[0].at("count").get<std::size_t>(), stored);
  const auto events = rows(influx.query("SELECT * FROM furrow_event WHERE run = '" + std::to_string(id) + "'"));
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].at("site"), "north field");
  EXPECT_EQ(events[1].at("tractor"), "JD6155");
  // furrow_decode: one series (the static tags its only tags), the link state a string field.
  const auto tag_keys = rows(influx.query("SHOW TAG KEYS FROM furrow_decode"));
  ASSERT_EQ(tag_keys.size(), 2u);
  EXPECT_EQ(tag_keys[0].at("tagKey"), "site");
  EXPECT_EQ(tag_keys[1].at("tagKey"), "tractor");
  const auto link = rows(influx.query("SELECT last(link_state) FROM furrow_decode WHERE site = 'north field'"));
  ASSERT_EQ(link.size(), 1u);
  EXPECT_TRUE(link[0].at("last").is_string() && !link[0].at("last").get<std::string>().empty()) << link[0].at("last");

  // The wrong password: refused, named, retried (at the longest backoff), nothing lost from the database.
  const json ws = status_once_failed(*wrong);
  EXPECT_NE(ws["last_error"].dump().find("InfluxDB refused the credentials (401"), std::string::npos) << ws.dump();
  EXPECT_NE(ws["last_error"].dump().find("check username 'logger'"), std::string::npos) << ws.dump();
  EXPECT_EQ(ws["written"], 0) << ws.dump();
  EXPECT_EQ(ws.dump().find("furrow pass"), std::string::npos) << "the password shows in /api/status";
  const json vs = status_once_failed(viewer);
  EXPECT_NE(vs["last_error"].dump().find("InfluxDB refused the credentials (403"), std::string::npos) << vs.dump();
  EXPECT_EQ(vs["written"], 0) << vs.dump();
  const std::string log = slurp(wrong_dir.file("serve.log"));
  EXPECT_NE(log.find("furrow serve: influxdb: InfluxDB refused the credentials (401"), std::string::npos) << log;
  EXPECT_GT(wrong_run.second, 50u);
  EXPECT_EQ(wrong_run.second, wrong_delivered) << "the database lost samples while InfluxDB refused";
}

// A loopback HTTP server that records every request and answers the first `refuse` of them 503.
struct RecordingServer {
  struct Request {
    std::string target, authorization, content_type, body;
    int answered = 0;
  };
  boost::asio::io_context io;
  boost::asio::ip::tcp::acceptor acceptor{io, {boost::asio::ip::make_address("127.0.0.1"), 0}};
  std::mutex mutex;
  std::vector<Request> requests;
  int refuse;
  std::atomic<bool> stopping{false};
  std::thread thread;
  explicit RecordingServer(int refuse_first) : refuse(refuse_first) {
    thread = std::thread([this] {
      while (!stopping) {
        boost::system::error_code ec;
        boost::asio::ip::tcp::socket s(io);
        acceptor.accept(s, ec);
        if (ec || stopping) return;
        boost::beast::flat_buffer buf;
        http::request<http::string_body> req;
        http::read(s, buf, req, ec);
        if (ec) continue;
        Request r{std::string(req.target()), std::string(req[http::field::authorization]),
                  std::string(req[http::field::content_type]), req.body()};
        {
          std::lock_guard<std::mutex> lock(mutex);
          r.answered = int(requests.size()) < refuse ? 503 : 204;
          requests.push_back(r);
        }
        http::response<http::string_body> res{static_cast<http::status>(r.answered), 11};
        if (r.answered == 503) res.body() = "{\"code\":\"unavailable\",\"message\":\"test says not yet\"}";
        res.prepare_payload();
        http::write(s, res, ec);
      }
    });
  }
  unsigned short port() const { return acceptor.local_endpoint().port(); }
  ~RecordingServer() {
    stopping = true;
    boost::system::error_code ec;
    boost::asio::ip::tcp::socket poke(io);
    poke.connect(acceptor.local_endpoint(), ec);  // wakes the blocking accept
    thread.join();
  }
};

TEST(InfluxOutput, V2WritesCarryOrgBucketAndTokenAndARetryLosesAndRepeatsNothing) {
  TempDir dir;
  RecordingServer server(2);
  std::ofstream(dir.file("influx.token")) << "s3cret-token\n";
  const auto udp = free_udp_port();
  Daemon d(F,
           args_with_config(dir, udp, {{"influxdb", {{"url", "http://127.0.0.1:" + std::to_string(server.port())},
                                                     {"org", "soil lab"}, {"bucket", "field-2026"},
                                                     {"token_file", dir.file("influx.token")}}}}),
           dir.file("serve.log"));
  const auto [id, stored] = log_a_run(d, udp, dir);
  const auto status = wait_written(d, stored + 2, 30s);  // two refusals: 1 s and 2 s of backoff
  EXPECT_EQ(status["retries"], 2) << status.dump();
  EXPECT_EQ(status["dropped"], 0) << status.dump();
  EXPECT_EQ(status.dump().find("s3cret"), std::string::npos) << "the token shows in /api/status";

  store::RunStore st(dir.file("f.db"));
  const auto samples = st.samples(id);
  std::map<std::uint64_t, int> seen;  // seq -> how many accepted posts carried it
  std::lock_guard<std::mutex> lock(server.mutex);
  ASSERT_GE(server.requests.size(), 3u);
  for (const auto& r : server.requests) {
    EXPECT_EQ(r.target, "/api/v2/write?org=soil%20lab&bucket=field-2026&precision=us");
    EXPECT_EQ(r.authorization, "Token s3cret-token");
    EXPECT_EQ(r.content_type, "text/plain; charset=utf-8");
    if (r.answered != 204) continue;
    std::istringstream lines(r.body);
    for (std::string line; std::getline(lines, line);) {
      const std::string prefix = "furrow_sample,run=" + std::to_string(id) + ",depth_mm=220,repeat=1,name=220\\ mm\\ #1 seq=";
      if (line.rfind(prefix, 0) != 0) continue;
      ++seen[std::stoull(line.substr(prefix.size()))];
    }
  }
  // The refused posts' lines went again, once: every stored sample accepted exactly once.
  ASSERT_EQ(seen.size(), samples.size());
  for (const auto& s : samples) EXPECT_EQ(seen[s.seq], 1) << "seq " << s.seq;
}

// A refused post's reason is last_error while the server refuses; once a post is taken, it is
// past, and /api/status says null (it said "HTTP 503" for ever after).
TEST(InfluxOutput, LastErrorIsNullOnceTheServerTakesThePostsAgain) {
  TempDir dir;
  RecordingServer server(1);
  const auto udp = free_udp_port();
  Daemon d(F, args_with_config(dir, udp, {{"influxdb", {{"url", "http://127.0.0.1:" + std::to_string(server.port())},
                                                        {"org", "o"}, {"bucket", "b"}}}}),
           dir.file("serve.log"));
  const auto [id, stored] = log_a_run(d, udp, dir);
  json st;
  for (const auto deadline = std::chrono::steady_clock::now() + 10s; std::chrono::steady_clock::now() < deadline;
       std::this_thread::sleep_for(50ms)) {
    st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["influxdb"];
    if (st["retries"].get<int>() >= 1) break;
  }
  // (The refusal is seen before the 1 s backoff ends, unless the machine is very slow.)
  if (st["written"] == 0) EXPECT_NE(st["last_error"].dump().find("HTTP 503"), std::string::npos) << st.dump();
  st = wait_written(d, stored + 2, 30s);
  EXPECT_EQ(st["retries"], 1) << st.dump();
  EXPECT_EQ(st["connected"], true) << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << "an error from before the server came back: " << st.dump();
  (void)id;
}

TEST(InfluxOutput, LineProtocolEscapesWhatWouldBreakALine) {
  outputs::RunEvent e{"gap", 7, 1766336400000000,
                      {{"reason", "link down: \"tty\" \\ gone\nagain"}, {"frames_lost", 12}, {"duration_s", 1.5},
                       {"skipped", nullptr}}};
  EXPECT_EQ(outputs::InfluxSink::event_line(e),
            "furrow_event,kind=gap,run=7 duration_s=1.5,frames_lost=12i,reason=\"link down: \\\"tty\\\" \\\\ gone again\" "
            "1766336400000000");
  EXPECT_EQ(outputs::influx_escape_key("a b,c=d"), "a\\ b\\,c\\=d");
  decoder::Sample s;
  s.seq = 3;
  s.t_s = 0.25;
  s.draft_n = 4211.5;
  s.force_n = {1, NAN, 2};  // an unknown channel is left out, not written as NaN
  const outputs::RunContext run{5, 1766336400000000, 220, 1, 1, ""};
  EXPECT_EQ(outputs::InfluxSink::sample_line(run, s),
            "furrow_sample,run=5,depth_mm=220,repeat=1 seq=3i,t_s=0.25,draft_n=4211.5,vertical_n=0,lateral_n=0,top_link_n=1,"
            "right_pin_n=2 1766336400250000");
  // Issue 40: the run's repeat and name as tags (escaped; a backslash made a slash), the static
  // tags on every line, and the link state a field of furrow_decode, not a tag.
  const outputs::RunContext named{5, 1766336400000000, 220, 1, 3, "wet, 2=\\b c"};
  const auto tags = outputs::InfluxSink::line_protocol_tags({{"site", "north field"}, {"tractor", "JD,6155"}});
  EXPECT_EQ(tags, ",site=north\\ field,tractor=JD\\,6155");
  const auto head = [](const std::string& line, const std::string& want) { return line.substr(0, want.size()) == want ? want : line; };
  std::string want = "furrow_sample,run=5,depth_mm=220,repeat=3,name=wet\\,\\ 2\\=/b\\ c,site=north\\ field,tractor=JD\\,6155 seq=3i";
  EXPECT_EQ(head(outputs::InfluxSink::sample_line(named, s, tags), want), want);
  want = "furrow_event,kind=gap,run=7,site=north\\ field,tractor=JD\\,6155 duration_s=1.5,";
  EXPECT_EQ(head(outputs::InfluxSink::event_line(e, tags), want), want);
  outputs::DecodeTick t;
  t.unix_us = 1766336401000000;
  t.link_state = "up";
  want = "furrow_decode,site=north\\ field,tractor=JD\\,6155 link_state=\"up\",bytes_in=0i,";
  EXPECT_EQ(head(outputs::InfluxSink::decode_line(t, tags), want), want);
}

}  // namespace
}  // namespace furrow::testing
