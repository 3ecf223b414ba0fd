// The MQTT output against a real broker (Debian's mosquitto, started here on a free loopback
// port): every committed sample of a run reaches a subscriber, batch by batch, in order; with
// no broker the daemon logs on, commits every sample, and /api/status shows the queue and the
// drops; a broker that comes up after the daemon, or is killed -9 and started again, is
// connected and sent the later samples, with last_error null again. Issue 40: a broker with a
// password file (the right password delivers, a wrong one is named) and a TLS listener with
// certificates made here by openssl (the right CA delivers, another is named).
#include <mosquitto.h>
#include <signal.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <mutex>

#include "daemon_helpers.hpp"
#include "furrow/common/utc_time.hpp"
#include "support/run_command.hpp"

namespace furrow::testing {
namespace {

using namespace daemon_helpers;

// mosquitto -c CONF on 127.0.0.1:PORT, no persistence, anonymous unless `rest` (the config's
// lines after the first listener's) says otherwise; killed at the end.
struct Broker {
  unsigned short port;
  pid_t pid = -1;
  // `at`: a port of the test's choosing (0: a free one).
  explicit Broker(const TempDir& dir, unsigned short at = 0, const std::string& rest = "allow_anonymous true\n")
      : port(at ? at : free_tcp_port()) {
    const std::string conf = dir.file("mosquitto.conf");
    std::ofstream(conf) << "persistence false\nlistener " << port << " 127.0.0.1\n" << rest;
    pid = fork();
    if (pid == 0) {
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 1);
      dup2(null, 2);
      execlp("mosquitto", "mosquitto", "-c", conf.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    boost::asio::io_context io;
    for (int i = 0; i < 100; ++i) {  // up to 5 s for it to listen
      boost::system::error_code ec;
      boost::asio::ip::tcp::socket s(io);
      s.connect({boost::asio::ip::make_address("127.0.0.1"), port}, ec);
      if (!ec) return;
      std::this_thread::sleep_for(50ms);
    }
    throw std::runtime_error("mosquitto did not start (is the mosquitto package installed?)");
  }
  // As a crash or a power cut would: no goodbye to the clients.
  void kill_nine() {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
  }
  ~Broker() {
    if (pid <= 0) return;
    kill(pid, SIGTERM);
    waitpid(pid, nullptr, 0);
  }
};

// A subscriber on TOPIC/#, collecting payloads.
struct Subscriber {
  mosquitto* m = nullptr;
  std::mutex mutex;
  std::vector<std::string> payloads, topics;
  // `setup`: what the client needs before it connects (a username and password).
  Subscriber(unsigned short port, const std::string& topic, const std::function<void(mosquitto*)>& setup = {}) {
    mosquitto_lib_init();
    m = mosquitto_new("furrow-test-subscriber", true, this);
    if (setup) setup(m);
    mosquitto_message_callback_set(m, [](mosquitto*, void* self, const mosquitto_message* msg) {
      auto* s = static_cast<Subscriber*>(self);
      std::lock_guard<std::mutex> lock(s->mutex);
      s->payloads.emplace_back(static_cast<const char*>(msg->payload), std::size_t(msg->payloadlen));
      s->topics.emplace_back(msg->topic);
    });
    if (mosquitto_connect(m, "127.0.0.1", port, 30) != MOSQ_ERR_SUCCESS) throw std::runtime_error("subscriber connect");
    mosquitto_subscribe(m, nullptr, (topic + "/#").c_str(), 1);
    mosquitto_loop_start(m);
  }
  ~Subscriber() {
    mosquitto_disconnect(m);
    mosquitto_loop_stop(m, true);
    mosquitto_destroy(m);
  }
  // Of every run, or of the run whose samples go to `only_topic`.
  std::size_t samples(const std::string& only_topic = "") {
    std::lock_guard<std::mutex> lock(mutex);
    std::size_t n = 0;
    for (std::size_t k = 0; k < payloads.size(); ++k)
      if (only_topic.empty() ? topics[k].ends_with("/samples") : topics[k] == only_topic)
        n += json::parse(payloads[k])["samples"].size();
    return n;
  }
  // The payloads of the topics ending in `suffix`, parsed.
  std::vector<json> parsed(const std::string& suffix) {
    std::lock_guard<std::mutex> lock(mutex);
    std::vector<json> out;
    for (std::size_t k = 0; k < payloads.size(); ++k)
      if (topics[k].ends_with(suffix)) out.push_back(json::parse(payloads[k]));
    return out;
  }
};

// The sink's /api/status once `done` holds of it, or after `timeout`.
template <typename Done>
json mqtt_status_when(const Daemon& d, Done done, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  json st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"];
  while (!done(st) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(100ms);
    st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"];
  }
  return st;
}

json mqtt_config(unsigned short port, int queue_limit) {
  return {{"mqtt", {{"host", "127.0.0.1"}, {"port", port}, {"topic", "furrow-test"}, {"queue_limit", queue_limit}}}};
}

TEST(MqttOutput, EveryCommittedSampleReachesASubscriberInOrder) {
  TempDir dir;
  Broker broker(dir);
  Subscriber sub(broker.port, "furrow-test");
  const auto udp = free_udp_port();
  const auto args = args_with_config(dir, udp, mqtt_config(broker.port, 1000));
  std::int64_t id = 0;
  std::size_t stored = 0;
  {
    Daemon d(F, args, dir.file("serve.log"));
    std::tie(id, stored) = log_a_run(d, udp, dir);
    ASSERT_GT(stored, 100u);
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (sub.samples() < stored && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
    // The queue empties soon after the last sample: the run's events and the decode counters
    // are published beside the samples, and one may still be in the queue at this instant.
    const auto status = mqtt_status_when(d, [](const json& s) { return s["queued"] == 0; }, 5s);
    EXPECT_EQ(status["connected"], true) << status.dump();
    EXPECT_EQ(status["dropped"], 0) << status.dump();
    EXPECT_EQ(status["queued"], 0) << status.dump();
  }
  EXPECT_EQ(sub.samples(), stored);
  // In order, each seq once, and the draft as stored.
  store::RunStore st(dir.file("f.db"));
  const auto samples = st.samples(id);
  const std::int64_t started_us = utc_iso8601_to_unix_us(st.get_run(id)->started_at);
  std::lock_guard<std::mutex> lock(sub.mutex);
  std::size_t k = 0;
  std::vector<json> events, ticks;
  const std::string run_topic = "furrow-test/runs/" + std::to_string(id);
  for (std::size_t m = 0; m < sub.payloads.size(); ++m) {
    if (sub.topics[m] == run_topic + "/events") events.push_back(json::parse(sub.payloads[m]));
    if (sub.topics[m] == "furrow-test/status/decode") ticks.push_back(json::parse(sub.payloads[m]));
    if (sub.topics[m] != run_topic + "/samples") continue;
    const json batch = json::parse(sub.payloads[m]);  // kept: a range-for over a temporary's member dangles
    for (const auto& s : batch["samples"]) {
      ASSERT_LT(k, samples.size());
      EXPECT_EQ(s["seq"].get<std::uint64_t>(), samples[k].seq);
      EXPECT_NEAR(s["draft_n"].get<double>(), samples[k].draft_n, 1e-5 * std::abs(samples[k].draft_n) + 1e-3);
      // Issue 40: absolute time on every sample, the run's start plus t_s, as the HDF5 export's t_utc_us.
      EXPECT_EQ(s["unix_us"].get<std::int64_t>(), started_us + std::llround(samples[k].t_s * 1e6)) << s.dump();
      ++k;
    }
  }
  EXPECT_EQ(k, samples.size());
  // The run's events, first and last, with what the store says of it; the decode counters
  // once a second, counting the frames that came.
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events.front()["kind"], "run_started");
  EXPECT_EQ(events.front()["depth_mm"], 220.0);
  EXPECT_EQ(events.back()["kind"], "run_stopped");
  EXPECT_EQ(events.back()["samples"].get<std::size_t>(), stored);
  EXPECT_EQ(events.back()["state"], "complete");
  ASSERT_GE(ticks.size(), 2u);  // a 3 s run
  EXPECT_GT(ticks.back()["counters"]["good_frames"].get<std::uint64_t>(), 100u) << ticks.back().dump();
}

TEST(MqttOutput, WithoutABrokerLoggingGoesOnAndTheDropsAreCounted) {
  TempDir dir;
  const unsigned short nobody = free_tcp_port();  // nothing listens there
  const auto udp = free_udp_port();
  const auto args = args_with_config(dir, udp, mqtt_config(nobody, 2));
  Daemon d(F, args, dir.file("serve.log"));
  const auto [id, stored] = log_a_run(d, udp, dir);
  // Every sample is in the database, though nothing could be sent.
  EXPECT_GT(stored, 100u);
  const auto status = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"];
  EXPECT_EQ(status["connected"], false) << status.dump();
  EXPECT_EQ(status["published"], 0) << status.dump();
  EXPECT_EQ(status["queued"], 2) << status.dump();  // the queue's limit, full
  EXPECT_GT(status["dropped"].get<int>(), 0) << status.dump();
  (void)id;
}

// The broker down when the daemon starts: the sink tries again (1 s doubling) until it comes up,
// then sends; killed -9 and started again, it is reconnected, and last_error is null each time
// the broker has taken the connection.
TEST(MqttOutput, ABrokerThatComesUpLateIsConnectedAndOneKilledNineIsReconnected) {
  TempDir dir;
  const unsigned short port = free_tcp_port();
  const auto udp = free_udp_port();
  Daemon d(F, args_with_config(dir, udp, mqtt_config(port, 1000)), dir.file("serve.log"));
  const auto connected = [](const json& st) { return st["connected"] == true; };
  log_a_run(d, udp, dir);
  auto st = api(d, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"];
  EXPECT_EQ(st["connected"], false) << st.dump();
  EXPECT_EQ(st["published"], 0) << st.dump();
  ASSERT_TRUE(st["last_error"].is_string()) << st.dump();
  EXPECT_NE(st["last_error"].get<std::string>().find("refused"), std::string::npos) << st.dump();

  auto broker = std::make_unique<Broker>(dir, port);
  st = mqtt_status_when(d, connected, 15s);
  ASSERT_EQ(st["connected"], true) << "the broker is up, the sink not connected to it: " << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << st.dump();
  {
    Subscriber sub(port, "furrow-test");
    const auto [id, stored] = log_a_run(d, udp, dir);
    const std::string topic = "furrow-test/runs/" + std::to_string(id) + "/samples";
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (sub.samples(topic) < stored && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
    EXPECT_EQ(sub.samples(topic), stored);
    // What waited in the queue for the broker went too: the first run's samples and events.
    EXPECT_GE(api(d, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"]["published"].get<int>(), 2) << st.dump();
  }

  broker->kill_nine();
  st = mqtt_status_when(d, [](const json& s) { return s["connected"] == false; }, 10s);
  EXPECT_EQ(st["connected"], false) << st.dump();
  EXPECT_TRUE(st["last_error"].is_string()) << st.dump();
  broker = std::make_unique<Broker>(dir, port);
  st = mqtt_status_when(d, connected, 20s);
  EXPECT_EQ(st["connected"], true) << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << "an error from before the reconnect: " << st.dump();
  Subscriber sub(port, "furrow-test");
  const auto [id, stored] = log_a_run(d, udp, dir);
  const std::string topic = "furrow-test/runs/" + std::to_string(id) + "/samples";
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (sub.samples(topic) < stored && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
  EXPECT_EQ(sub.samples(topic), stored);
}

// Issue 40's tests run two daemons at once, one set up right and one wrong, each logging a
// short run: the right one's samples reach the broker; the wrong one says why not, on stderr
// and in /api/status, and its database has every sample. A daemon and its folder.
struct Side {
  TempDir dir;
  unsigned short udp = free_udp_port();
  std::unique_ptr<Daemon> daemon;
  std::pair<std::int64_t, std::size_t> run;  // id, stored
  std::size_t delivered = 0;
  void start(const json& mqtt) { daemon = std::make_unique<Daemon>(F, args_with_config(dir, udp, {{"mqtt", mqtt}}), dir.file("serve.log")); }
  json status() const { return api(*daemon, "GET", "/api/status", nullptr, 200)["outputs"]["mqtt"]; }
  std::string log() const { return slurp(dir.file("serve.log")); }
};

// Logs a 1.5 s run on both at once (`fields`: the right one's name, repeat), with a tare
// window of 0.5 s (the built-in calibration's 2 s would hold every sample back to the stop).
void log_both(Side& right, Side& wrong, json fields) {
  fields["tare_window_s"] = 0.5;
  std::thread other([&] { wrong.run = log_a_run(*wrong.daemon, wrong.udp, wrong.dir, 1.5, {{"tare_window_s", 0.5}}, &wrong.delivered); });
  right.run = log_a_run(*right.daemon, right.udp, right.dir, 1.5, fields, &right.delivered);
  other.join();
}

// The wrong side's state, once it names its failure: not connected, nothing published, the
// reason (`want`) in last_error and on stderr, and every sample in its database.
void expect_named_failure(const Side& wrong, const std::string& want) {
  const auto st = mqtt_status_when(*wrong.daemon, [&](const json& s) { return s["last_error"].dump().find(want) != std::string::npos; }, 5s);
  EXPECT_EQ(st["connected"], false) << st.dump();
  EXPECT_EQ(st["published"], 0) << st.dump();
  EXPECT_NE(st["last_error"].dump().find(want), std::string::npos) << st.dump();
  EXPECT_NE(wrong.log().find("furrow serve: mqtt: "), std::string::npos) << wrong.log();
  EXPECT_NE(wrong.log().find(want), std::string::npos) << wrong.log();
  EXPECT_GT(wrong.run.second, 50u);
  EXPECT_EQ(wrong.run.second, wrong.delivered) << "the database lost samples while the broker refused";
}

// Waits until the subscriber has `stored` samples on TOPIC/runs/ID/samples.
void wait_samples(Subscriber& sub, const std::string& topic, std::size_t stored) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (sub.samples(topic) < stored && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(50ms);
  EXPECT_EQ(sub.samples(topic), stored);
}

// A broker with a password file and no anonymous client. The right daemon's password is in
// its password_file; the wrong one has none there, so it takes $CREDENTIALS_DIRECTORY's
// mqtt-password (wrong) before $FURROW_MQTT_PASSWORD (right): the order documented.
TEST(MqttOutput, APasswordFileBrokerTakesTheRightPasswordAndNamesAWrongOne) {
  Side right, wrong;
  const std::string passwd = right.dir.file("mosquitto.passwd");
  ASSERT_EQ(run_command("mosquitto_passwd -b -c " + passwd + " furrow 'tilled 4 times'", right.dir).status, 0);
  Broker broker(right.dir, 0, "allow_anonymous false\npassword_file " + passwd + "\n");
  Subscriber sub(broker.port, "furrow-test", [](mosquitto* m) { mosquitto_username_pw_set(m, "furrow", "tilled 4 times"); });
  std::ofstream(right.dir.file("mqtt.password")) << "tilled 4 times\n";
  std::filesystem::create_directories(wrong.dir.file("credentials"));
  std::ofstream(wrong.dir.file("credentials/mqtt-password")) << "tilled 3 times\n";
  const json tags = {{"site", "north field"}, {"tractor", "JD6155"}};
  json mqtt = {{"host", "127.0.0.1"}, {"port", broker.port}, {"topic", "furrow-test"}, {"username", "furrow"}, {"tags", tags}};
  {
    const ScopedEnv creds("CREDENTIALS_DIRECTORY", wrong.dir.file("credentials"));
    const ScopedEnv env("FURROW_MQTT_PASSWORD", "tilled 4 times");
    json r = mqtt;
    r["password_file"] = right.dir.file("mqtt.password");
    right.start(r);
    mqtt["client_id"] = "furrow-wrong";
    wrong.start(mqtt);
  }
  log_both(right, wrong, {{"name", "north \"strip\" 2"}, {"repeat", 2}});
  wait_samples(sub, "furrow-test/runs/" + std::to_string(right.run.first) + "/samples", right.run.second);
  EXPECT_EQ(right.run.second, right.delivered);
  const auto st = right.status();
  EXPECT_EQ(st["connected"], true) << st.dump();
  EXPECT_EQ(st["username"], "furrow") << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << st.dump();
  EXPECT_EQ(st.dump().find("tilled"), std::string::npos) << "the password shows in /api/status";
  // The run's name, repeat and the static tags in every batch; the tags in its events too.
  for (const auto& batch : sub.parsed("/samples")) {
    EXPECT_EQ(batch["name"], "north \"strip\" 2") << batch.dump();
    EXPECT_EQ(batch["repeat"], 2) << batch.dump();
    EXPECT_EQ(batch["depth_mm"], 220) << batch.dump();
    EXPECT_EQ(batch["tags"], tags) << batch.dump();
  }
  const auto events = sub.parsed("/events"), ticks = sub.parsed("/status/decode");
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front()["tags"], tags) << events.front().dump();
  ASSERT_FALSE(ticks.empty());
  EXPECT_EQ(ticks.back()["tags"], tags) << ticks.back().dump();
  expect_named_failure(wrong, "refused the connection: not authorised");
  EXPECT_NE(wrong.status()["last_error"].dump().find("check the username 'furrow'"), std::string::npos) << wrong.status().dump();
}

// openssl, quietly, in `dir`; fails the test if it fails.
void openssl(const TempDir& dir, const std::string& args) {
  const auto r = run_command("cd " + dir.file("") + " && openssl " + args, dir);
  ASSERT_EQ(r.status, 0) << "openssl " << args << ": " << r.err;
}

// A CA (NAME.pem, NAME.key) and, signed by it, a certificate for 127.0.0.1 (LEAF.pem,
// LEAF.key): EC P-256, made in milliseconds.
void make_ca(const TempDir& dir, const std::string& name) {
  openssl(dir, "req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 -subj /CN=" + name + " -keyout " +
                   name + ".key -out " + name + ".pem");
}
void make_leaf(const TempDir& dir, const std::string& ca, const std::string& leaf) {
  std::ofstream(dir.file(leaf + ".ext")) << "subjectAltName=IP:127.0.0.1\n";
  openssl(dir, "req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -subj /CN=127.0.0.1 -keyout " + leaf + ".key -out " +
                   leaf + ".csr");
  openssl(dir, "x509 -req -in " + leaf + ".csr -CA " + ca + ".pem -CAkey " + ca + ".key -CAcreateserial -days 2 -extfile " + leaf +
                   ".ext -out " + leaf + ".pem");
  // mosquitto started as root reads its files as the user mosquitto: a test key, readable by all.
  std::filesystem::permissions(dir.file(leaf + ".key"), std::filesystem::perms::others_read, std::filesystem::perm_options::add);
}

// A TLS listener that wants a client certificate, beside a plain one for the test's subscriber.
// The right daemon trusts the CA that signed the broker's certificate and shows its own; the
// wrong one trusts another CA, and its state says the certificate failed verification.
TEST(MqttOutput, ATlsListenerTakesTheRightCaAndAClientCertificateAndNamesAWrongCa) {
  Side right, wrong;
  const TempDir& d = right.dir;
  make_ca(d, "lab-ca");
  make_ca(d, "other-ca");
  make_leaf(d, "lab-ca", "broker");
  make_leaf(d, "lab-ca", "client");
  const unsigned short tls_port = free_tcp_port();
  Broker broker(d, 0,
                "allow_anonymous true\nlistener " + std::to_string(tls_port) + " 127.0.0.1\ncafile " + d.file("lab-ca.pem") +
                    "\ncertfile " + d.file("broker.pem") + "\nkeyfile " + d.file("broker.key") + "\nrequire_certificate true\n");
  Subscriber sub(broker.port, "furrow-test");
  const json mqtt = {{"host", "127.0.0.1"}, {"port", tls_port}, {"topic", "furrow-test"}};
  json r = mqtt, w = mqtt;
  r["tls"] = {{"ca_file", d.file("lab-ca.pem")}, {"cert_file", d.file("client.pem")}, {"key_file", d.file("client.key")}};
  w["tls"] = {{"ca_file", d.file("other-ca.pem")}};
  w["client_id"] = "furrow-wrong";
  right.start(r);
  wrong.start(w);
  log_both(right, wrong, json::object());
  wait_samples(sub, "furrow-test/runs/" + std::to_string(right.run.first) + "/samples", right.run.second);
  const auto st = right.status();
  EXPECT_EQ(st["connected"], true) << st.dump();
  EXPECT_EQ(st["tls"], true) << st.dump();
  EXPECT_EQ(st["last_error"], nullptr) << st.dump();
  expect_named_failure(wrong, "certificate verify failed");
  EXPECT_NE(wrong.status()["last_error"].dump().find("TLS with 127.0.0.1:"), std::string::npos) << wrong.status().dump();
}

}  // namespace
}  // namespace furrow::testing
