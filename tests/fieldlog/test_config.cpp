#include <gtest/gtest.h>

#include "config_files.hpp"
#include "furrow/common/error.hpp"
#include "furrow/outputs/influx_sink.hpp"
#include "furrow/outputs/mqtt_sink.hpp"
#include "furrow/outputs/registry.hpp"
#include "support/doc_blocks.hpp"
#include "support/temp_dir.hpp"

#include <cstdlib>
#include <fstream>

using furrow::app::ServeConfig;
using furrow::web::is_loopback_address;
using nlohmann::json;

namespace {
furrow::outputs::MqttSinkConfig mqtt_of(const ServeConfig& c) {
  return furrow::outputs::MqttSinkConfig::from_json(furrow::JsonObject(c.outputs.at("mqtt"), "mqtt"));
}
furrow::outputs::InfluxSinkConfig influxdb_of(const ServeConfig& c) {
  return furrow::outputs::InfluxSinkConfig::from_json(furrow::JsonObject(c.outputs.at("influxdb"), "influxdb"));
}
}  // namespace

TEST(ServeConfig, DocumentedExampleLoads) {
  const auto c = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "config-example")), "doc");
  EXPECT_EQ(c.source, "serial:///dev/ttyUSB0?baud=115200");
  EXPECT_EQ(c.http.port, 8080);
  EXPECT_EQ(c.commit_interval_ms, 500);
  EXPECT_EQ(c.reconnect.max.count(), 5000);
  EXPECT_EQ(c.calibration, "/etc/furrow/calibration-2026-04.json");
  EXPECT_TRUE(c.soil_calibration.automatic());
  EXPECT_EQ(c.soil_calibration.calibrate_at_depth_mm, 220);
  EXPECT_EQ(c.soil_calibration.sim_replicas, 2);
  EXPECT_EQ(c.soil_calibration.soil_test_spheres, 3000);
  EXPECT_TRUE(c.outputs.count("mqtt"));
  EXPECT_EQ(mqtt_of(c).port, 8883);
  EXPECT_EQ(mqtt_of(c).queue_limit, 1000u);
  EXPECT_FALSE(ServeConfig{}.outputs.count("mqtt"));
  EXPECT_TRUE(c.outputs.count("influxdb"));
  EXPECT_EQ(influxdb_of(c).bucket, "field-2026");
  EXPECT_EQ(influxdb_of(c).token_file, "/etc/furrow/influxdb.token");
  EXPECT_FALSE(ServeConfig{}.outputs.count("influxdb"));
  // The token file is read when the daemon starts: a missing one is named.
  try {
    (void)furrow::outputs::make_output("influxdb", c.outputs.at("influxdb"));
    ADD_FAILURE() << "no token file, and no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/etc/furrow/influxdb.token"), std::string::npos) << e.what();
  }
  for (const char* bad : {R"({"influxdb": {"api": "v2"}})", R"({"influxdb": {"url": "https://h:8086", "org": "o", "bucket": "b"}})",
                          R"({"influxdb": {"url": "http://h:8086", "org": "o"}})", R"({"influxdb": {"url": "http://h:8086", "api": "v1"}})",
                          R"({"influxdb": {"url": "http://h", "org": "o", "bucket": "b"}})",
                          R"({"influxdb": {"url": "http://h:8086", "org": "o", "bucket": "b", "token": "t"}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "c.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("c.json"), std::string::npos) << e.what();
    }
  }
  for (const char* bad : {R"({"mqtt": {"port": 1883}})", R"({"mqtt": {"host": "h", "topic": "a/#"}})",
                          R"({"mqtt": {"host": "h", "queue_limit": 0}})", R"({"mqtt": {"host": "h", "qos": 2}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "c.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("c.json"), std::string::npos) << e.what();
    }
  }
}

// Issue 40: the outputs' credentials, TLS and static tags as documented, and every mistake an
// error that names the section and the field.
TEST(ServeConfig, OutputCredentialsTlsAndTagsAreReadAndTheirErrorsNameTheField) {
  const auto c = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "config-example")), "doc");
  const auto m = mqtt_of(c);
  EXPECT_EQ(m.username, "furrow");
  EXPECT_EQ(m.password_file, "/etc/furrow/mqtt.password");
  ASSERT_TRUE(m.tls.has_value());
  EXPECT_EQ(m.tls->ca_file, "/etc/furrow/lab-ca.pem");
  const furrow::outputs::StaticTags tags = {{"site", "north-field"}, {"tractor", "JD6155"}};
  EXPECT_EQ(m.tags, tags);
  EXPECT_EQ(influxdb_of(c).tags, tags);
  const auto v1 = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "outputs-v1-example")), "doc");
  const auto i = influxdb_of(v1);
  EXPECT_EQ(i.api, "v1");
  EXPECT_EQ(i.username, "furrow");
  EXPECT_EQ(i.password_file, "/etc/furrow/influxdb.password");
  EXPECT_EQ(i.tags, tags);
  EXPECT_EQ(mqtt_of(v1).port, 1883);
  EXPECT_FALSE(mqtt_of(v1).tls.has_value());
  const std::pair<const char*, const char*> bad[] = {
      {R"({"mqtt": {"host": "h", "password": "x"}})", "c.json.mqtt: field 'password': is not read from the config file"},
      {R"({"mqtt": {"host": "h", "password_file": "/p"}})", "c.json.mqtt: field 'password_file': needs a username"},
      {R"({"mqtt": {"host": "h", "username": ""}})", "c.json.mqtt: field 'username': must not be empty"},
      {R"({"mqtt": {"host": "h", "tls": {}}})", "c.json.mqtt.tls: field 'ca_file': is needed"},
      {R"({"mqtt": {"host": "h", "tls": {"ca_file": "/ca", "cert_file": "/c"}}})", "c.json.mqtt.tls: field 'key_file': a client"},
      {R"({"mqtt": {"host": "h", "tls": {"ca_file": "/ca", "verify": false}}})", "c.json.mqtt.tls: unknown key 'verify'"},
      {R"({"mqtt": {"host": "h", "tls": "/ca"}})", "c.json.mqtt.tls: expected a JSON object"},
      {R"({"mqtt": {"host": "h", "tags": {"": "x"}}})", "c.json.mqtt.tags: field '': the key is empty"},
      {R"({"mqtt": {"host": "h", "tags": {"site": ""}}})", "c.json.mqtt.tags: field 'site': the value is empty"},
      {R"({"mqtt": {"host": "h", "tags": {"site": 3}}})", "c.json.mqtt.tags: field 'site': expected a string"},
      {R"({"mqtt": {"host": "h", "tags": ["site"]}})", "c.json.mqtt.tags: expected a JSON object"},
      {R"({"influxdb": {"url": "http://h:1", "org": "o", "bucket": "b", "tags": {"run": "x"}}})",
       "c.json.influxdb.tags: field 'run': is a tag furrow writes itself"},
      {R"({"influxdb": {"url": "http://h:1", "org": "o", "bucket": "b", "tags": {"_field": "x"}}})",
       "c.json.influxdb.tags: field '_field': keys starting with '_'"},
      {R"({"influxdb": {"url": "http://h:1", "org": "o", "bucket": "b", "tags": {"a": "b\\c"}}})",
       "c.json.influxdb.tags: field 'a': the value holds a backslash"},
      {R"({"influxdb": {"url": "http://h:1", "org": "o", "bucket": "b", "tags": {"a\nb": "c"}}})", "the key holds a control character"},
      {R"({"influxdb": {"url": "http://h:1", "org": "o", "bucket": "b", "username": "u"}})",
       "c.json.influxdb: field 'username': is for the v1 API"},
      {R"({"influxdb": {"url": "http://h:1", "api": "v1", "db": "d", "username": "a:b"}})",
       "c.json.influxdb: field 'username': cannot hold a ':'"},
      {R"({"influxdb": {"url": "http://h:1", "api": "v1", "db": "d", "password_file": "/p"}})",
       "c.json.influxdb: field 'password_file': needs a username"},
      {R"({"influxdb": {"url": "http://h:1", "api": "v1", "db": "d", "username": "u", "token_file": "/t"}})",
       "c.json.influxdb: field 'token_file': cannot go with username"},
      {R"({"influxdb": {"url": "http://h:1", "api": "v1", "db": "d", "username": "u", "password": "p"}})",
       "c.json.influxdb: field 'password': is not read from the config file"},
  };
  for (const auto& [text, want] : bad) {
    try {
      ServeConfig::from_json(json::parse(text), "c.json");
      ADD_FAILURE() << "accepted " << text;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
  // The files are read when the daemon starts: a missing CA is named by its field.
  try {
    (void)furrow::outputs::make_output("mqtt", json::parse(R"({"host": "h", "tls": {"ca_file": "/nonexistent/ca.pem"}})"));
    ADD_FAILURE() << "no CA file, and no error";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("config.mqtt.tls: field 'ca_file': /nonexistent/ca.pem: cannot be read"), std::string::npos)
        << e.what();
  }
}

// Where an output's password comes from, in order: its *_file, systemd's credential, the
// environment; sent as HTTP Basic auth.
TEST(ServeConfig, InfluxPasswordPrecedenceAndBasicAuth) {
  furrow::testing::TempDir dir;
  std::ofstream(dir.file("pw")) << "from file  \n";
  std::ofstream(dir.file("influx-password")) << "from credential\n";
  unsetenv("CREDENTIALS_DIRECTORY");
  unsetenv("FURROW_INFLUX_PASSWORD");
  furrow::outputs::InfluxSinkConfig q;
  q.api = "v1";
  q.db = "d";
  q.username = "logger";
  EXPECT_THROW(q.read_secrets(), furrow::Error);  // a username and no password anywhere
  setenv("FURROW_INFLUX_PASSWORD", "furrow, pass", 1);
  q.read_secrets();
  EXPECT_EQ(q.password, "furrow, pass");
  EXPECT_EQ(q.authorization(), "Basic bG9nZ2VyOmZ1cnJvdywgcGFzcw==");
  setenv("CREDENTIALS_DIRECTORY", dir.file("").c_str(), 1);
  q.read_secrets();
  EXPECT_EQ(q.password, "from credential");
  q.password_file = dir.file("pw");
  q.read_secrets();
  EXPECT_EQ(q.password, "from file");
  unsetenv("CREDENTIALS_DIRECTORY");
  unsetenv("FURROW_INFLUX_PASSWORD");
  q.username = "a";
  q.password = "b";
  EXPECT_EQ(q.authorization(), "Basic YTpi");
  q.username.clear();
  q.token = "t0k";
  EXPECT_EQ(q.authorization(), "Token t0k");
}

// The preset the daemon simulates on: the soil law's calibration preset when it calibrates
// (quick-long for the cohesive soil, quick for the cemented one), quick as printed when it does
// not, and sim_preset when it is given; its JSON form says which.
TEST(ServeConfig, TheSimulationPresetFollowsTheSoilLawUnlessGiven) {
  EXPECT_EQ(ServeConfig{}.preset(), "quick-long");
  EXPECT_EQ(ServeConfig{}.to_json()["sim_preset"], "quick-long");
  const auto cem = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"soil_law": "cemented"}})"), "s");
  EXPECT_EQ(cem.preset(), "quick");
  const auto off = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"mode": "off"}})"), "s");
  EXPECT_EQ(off.preset(), "quick");
  const auto given = ServeConfig::from_json(json::parse(R"({"sim_preset": "test"})"), "s");
  EXPECT_EQ(given.preset(), "test");
  EXPECT_EQ(given.to_json()["sim_preset"], "test");
}

TEST(ServeConfig, SoilCalibrationIsAutoByDefaultAndItsKeysAreChecked) {
  EXPECT_TRUE(ServeConfig{}.soil_calibration.automatic());
  const auto off = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"mode": "off"}})"), "s");
  EXPECT_FALSE(off.soil_calibration.automatic());
  EXPECT_EQ(off.to_json()["soil_calibration"]["mode"], "off");
  // The soil law: cohesive by default, cemented by name, anything else an error naming the key.
  EXPECT_EQ(ServeConfig{}.soil_calibration.soil_law, "cohesive");
  const auto cem = ServeConfig::from_json(json::parse(R"({"soil_calibration": {"soil_law": "cemented"}})"), "s");
  EXPECT_EQ(cem.soil_calibration.soil_law, "cemented");
  EXPECT_EQ(cem.to_json()["soil_calibration"]["soil_law"], "cemented");
  try {
    ServeConfig::from_json(json::parse(R"({"soil_calibration": {"soil_law": "bonded"}})"), "serve.json");
    ADD_FAILURE() << "accepted soil_law bonded";
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("soil_law"), std::string::npos) << e.what();
  }
  for (const char* bad : {R"({"soil_calibration": {"mode": "manual"}})", R"({"soil_calibration": {"replicas": 0}})",
                          R"({"soil_calibration": {"calibrate_at_depth_mm": -1}})", R"({"soil_calibration": {"depth": 220}})",
                          R"({"soil_calibration": {"soil_test_spheres": 10}})"}) {
    try {
      ServeConfig::from_json(json::parse(bad), "serve.json");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const furrow::Error& e) {
      EXPECT_NE(std::string(e.what()).find("serve.json"), std::string::npos) << e.what();
    }
  }
}

TEST(ServeConfig, UnknownKeyIsNamed) {
  try {
    ServeConfig::from_json(json::parse(R"({"sorce": "udp://127.0.0.1:5000"})"), "serve.json");
    FAIL();
  } catch (const furrow::Error& e) {
    EXPECT_NE(std::string(e.what()).find("serve.json: unknown key 'sorce'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"adress": "127.0.0.1"}})"), "s"), furrow::Error);
}

TEST(ServeConfig, NonLoopbackNeedsAToken) {
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0"}})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0", "token": "short"}})"), "s"), furrow::Error);
  const auto c = ServeConfig::from_json(json::parse(R"({"http": {"address": "0.0.0.0", "token": "0123456789abcdef0123"}})"), "s");
  EXPECT_EQ(*c.http.token, "0123456789abcdef0123");
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_FALSE(is_loopback_address("192.168.1.5"));
}

TEST(ServeConfig, RangesChecked) {
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"commit_interval_ms": 5000})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"http": {"port": 70000}})"), "s"), furrow::Error);
}

TEST(ServeConfig, WorkerSettings) {
  const ServeConfig d;
  EXPECT_TRUE(d.run_worker);
  EXPECT_EQ(d.result_dir, "results");
  EXPECT_EQ(d.bed_cache_dir, "");
  const auto c = ServeConfig::from_json(json::parse(furrow::testing::doc_block("docs/config.md", "config-example")), "doc");
  EXPECT_EQ(c.result_dir, "/var/lib/furrow/results");
  EXPECT_TRUE(c.run_worker);
  const auto off = ServeConfig::from_json(
      json::parse(R"({"run_worker": false, "worker_threads": 2, "worker_stale_after_s": 4, "bed_cache_dir": "/tmp/b"})"), "s");
  EXPECT_FALSE(off.run_worker);
  EXPECT_EQ(off.worker_threads, 2);
  EXPECT_EQ(off.worker_stale_after_s, 4);
  EXPECT_EQ(off.bed_cache_dir, "/tmp/b");
  EXPECT_EQ(off.to_json()["worker_stale_after_s"], 4);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"worker_stale_after_s": 0})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"worker_threads": -1})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"checkpoint_every_s": 0})"), "s"), furrow::Error);
  EXPECT_THROW(ServeConfig::from_json(json::parse(R"({"result_dir": ""})"), "s"), furrow::Error);
}
