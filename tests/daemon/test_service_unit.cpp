// `furrow serve` as packaging/furrow.service runs it: ExecStart passes --config and then
// $FURROW_SERVE_ARGS, so flags override the file and a repeated flag counts as its last; the
// API token comes from systemd's credentials directory (LoadCredential=furrow-api-token); a
// link that fails is logged on stderr, at journald's error level, once and not per retry.
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon_helpers.hpp"

namespace furrow::testing {
namespace {

using namespace daemon_helpers;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::vector<std::string> quiet_args() { return {"--port", "0", "--no-worker", "--soil-calibration", "off"}; }

TEST(Service, FlagsAfterTheConfigOverrideItAndARepeatedFlagCountsAsItsLast) {
  TempDir dir;
  std::ofstream(dir.file("one.json")) << json{{"database", dir.file("one.db")}, {"journal_dir", dir.file("journal-one")}}.dump();
  std::ofstream(dir.file("two.json")) << json{{"database", dir.file("two.db")}, {"journal_dir", dir.file("journal-two")}}.dump();
  // As the unit runs it: --config from ExecStart, then FURROW_SERVE_ARGS with another
  // --config and two --db (before: "--db: At Most 1 required but received 2").
  auto args = quiet_args();
  args.insert(args.begin(), {"--config", dir.file("one.json"), "--config", dir.file("two.json"), "--db", dir.file("flag.db"),
                             "--db", dir.file("last.db")});
  auto d = std::make_unique<Daemon>(F, args, dir.file("serve.log"));
  EXPECT_EQ(web::http_request(d->endpoint(), "GET", "/api/status", "").status, 200);
  kill(d->pid(), SIGTERM);
  d.reset();
  namespace fs = std::filesystem;
  EXPECT_TRUE(fs::exists(dir.file("last.db"))) << slurp(dir.file("serve.log"));
  EXPECT_FALSE(fs::exists(dir.file("flag.db")));
  EXPECT_FALSE(fs::exists(dir.file("one.db")));
  EXPECT_FALSE(fs::exists(dir.file("two.db")));
  EXPECT_TRUE(fs::is_directory(dir.file("journal-two")));
  EXPECT_FALSE(fs::exists(dir.file("journal-one")));
}

TEST(Service, TheApiTokenComesFromTheCredentialsDirectory) {
  TempDir dir;
  std::filesystem::create_directories(dir.file("creds"));
  const std::string token = "credential-token-0123456789";
  std::ofstream(dir.file("creds/furrow-api-token")) << token << "\n";
  // Off loopback a token is required: one from the credential is enough (the file's own
  // check waits for it).
  std::ofstream(dir.file("serve.json")) << json{{"http", {{"address", "0.0.0.0"}}}}.dump();
  auto args = base_args(dir, "udp://127.0.0.1:" + std::to_string(free_udp_port()));
  args.insert(args.end(), {"--config", dir.file("serve.json")});
  ::setenv("CREDENTIALS_DIRECTORY", dir.file("creds").c_str(), 1);
  auto d = std::make_unique<Daemon>(F, args, dir.file("serve.log"));
  ::unsetenv("CREDENTIALS_DIRECTORY");
  web::Endpoint ep = d->endpoint();
  ep.host = "127.0.0.1";
  EXPECT_EQ(web::http_request(ep, "GET", "/api/status", "").status, 401);
  ep.token = token;
  EXPECT_EQ(web::http_request(ep, "GET", "/api/status", "").status, 200);
  ep.token = "credential-token-wrong-56789";
  EXPECT_EQ(web::http_request(ep, "GET", "/api/status", "").status, 401);
}

TEST(Service, AMissingSerialDeviceIsLoggedOnceAsAnErrorNotAtEveryRetry) {
  TempDir dir;
  // Retries every 20..40 ms: dozens of them while the test waits.
  std::ofstream(dir.file("serve.json")) << json{{"reconnect", {{"initial_ms", 20}, {"max_ms", 40}, {"factor", 2}}}}.dump();
  auto args = base_args(dir, "serial:///dev/ttyFURROW-NOPE?baud=9600");
  args.insert(args.end(), {"--config", dir.file("serve.json")});
  ::setenv("JOURNAL_STREAM", "8:12345", 1);
  auto d = std::make_unique<Daemon>(F, args, dir.file("serve.log"));
  ::unsetenv("JOURNAL_STREAM");
  std::this_thread::sleep_for(1500ms);
  const json st = api(*d, "GET", "/api/status", nullptr, 200);
  EXPECT_EQ(st["link"]["state"], "down") << st.dump();
  kill(d->pid(), SIGTERM);
  d.reset();
  const std::string log = slurp(dir.file("serve.log"));
  EXPECT_EQ(count_of(log, "<3>furrow serve: serial:///dev/ttyFURROW-NOPE?baud=9600: link down: "), 1u) << log;
}

}  // namespace
}  // namespace furrow::testing
